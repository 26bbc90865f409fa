"""The master's per-step fast path (one vector of the latest outputs, ports that are
slices of it, gathers by take, argtype-free ctypes calls, the finite check of a row)
must compute exactly what the plain way computes: fmpy's own getReal/setReal, value by
value, looked up by name.  Any slip in the slices, the gather indices or the
Gauss-Seidel/Jacobi order shows as a difference in the last bit."""
from __future__ import annotations

import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from subjugator.engine.ports import RealPort
from subjugator.engine.observers import first_non_finite
from subjugator.paths import REPO

STOP = "20"   # s: 2000 steps of the paper scenario, EKF, saturation and noise included

#: One run in a fresh process (a pythonfmu FMU loads once per process): the master as it
#: is ("fast") or with every FMU wrapped in a unit that moves values the plain way ("plain"),
#: through the engine's public unit protocol.
DRIVER = r'''
import json, os, sys
import numpy as np
from subjugator.engine import CoSimulation
from subjugator.ssp import read_ssd
from subjugator.paths import PAPER_SYSTEM

class Plain:
    """An FMU unit whose transfers go through fmpy's generic getReal/setReal (getInteger/setInteger
    for the counters), one value at a time, by name."""
    def __init__(self, fmu):
        self.fmu = fmu
        self.name, self.variables, self.output_names = fmu.name, fmu.variables, fmu.output_names
        self.messages = fmu.messages
    def instantiate(self): self.fmu.instantiate()
    def set_value(self, name, value): self.fmu.set_value(name, value)
    def enter_initialization(self, start, stop): self.fmu.enter_initialization(start, stop)
    def exit_initialization(self): self.fmu.exit_initialization()
    def step(self, t, h): self.fmu.step(t, h)
    def release(self): return self.fmu.release()
    def connect(self, latest, outputs, inputs):
        self.latest, self.outputs, self.inputs = latest, outputs, list(inputs)
    def _reference(self, name): return self.fmu.scalars[name].valueReference
    def _integer(self, name): return self.fmu.scalars[name].type == "Integer"
    def read_outputs(self):
        for offset, name in enumerate(self.output_names):
            get = self.fmu.slave.getInteger if self._integer(name) else self.fmu.slave.getReal
            self.latest[self.outputs.start + offset] = get([self._reference(name)])[0]
    def write_inputs(self):
        for name, source in self.inputs:
            if self._integer(name):
                self.fmu.slave.setInteger([self._reference(name)], [int(self.latest[source])])
            else:
                self.fmu.slave.setReal([self._reference(name)], [float(self.latest[source])])

kind, algorithm, stop, out = sys.argv[1:]
simulation = CoSimulation(read_ssd(PAPER_SYSTEM), algorithm=algorithm, stop_time=float(stop))
execution = simulation.prepare()
if kind == "plain":
    execution.units = {name: Plain(unit) for name, unit in execution.units.items()}
report = execution.run()
np.save(out, simulation.recorder.recorded())
print(json.dumps({"ok": report.error is None, "error": str(report.error), "columns": report.columns}))
sys.stdout.flush()
os._exit(0)
'''


def _run(kind: str, algorithm: str, out: Path) -> tuple[dict, np.ndarray]:
    done = subprocess.run([sys.executable, "-c", DRIVER, kind, algorithm, STOP, str(out)], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["ok"], report["error"]
    return report, np.load(out)


def test_fast_path_is_bit_identical_to_plain_transfers(tmp_path: Path) -> None:
    """Both algorithms, and they must differ from each other, or the comparison could not
    tell Gauss-Seidel from Jacobi order."""
    runs = [(kind, algorithm) for algorithm in ("gauss-seidel", "jacobi") for kind in ("fast", "plain")]
    with ThreadPoolExecutor(max_workers=2) as pool:
        results = dict(zip(runs, pool.map(lambda run: _run(*run, tmp_path / f"{run[0]}_{run[1]}.npy"), runs)))
    for algorithm in ("gauss-seidel", "jacobi"):
        (fast, fast_data), (plain, plain_data) = results["fast", algorithm], results["plain", algorithm]
        assert fast["columns"] == plain["columns"]
        assert fast_data.shape == plain_data.shape == (2001, len(fast["columns"]))
        assert (np.ptp(fast_data, axis=0) > 0).sum() > 40, "the comparison must cover signals that change"
        assert np.array_equal(fast_data, plain_data), f"{algorithm}: the fast path changed the results"
    assert not np.array_equal(results["fast", "gauss-seidel"][1], results["fast", "jacobi"][1])


@pytest.mark.filterwarnings("ignore:invalid value encountered in dot")   # inf * 0, meant
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize("position", [0, 1, 40, 80])
def test_first_non_finite_names_the_first_bad_value(bad: float, position: int) -> None:
    row = np.linspace(-3.0, 7.0, 81)
    row[position] = bad
    if position + 3 < len(row):
        row[position + 3] = np.nan                 # a later one is not reported
    assert first_non_finite(row, np.zeros(81)) == position


def test_first_non_finite_accepts_large_finite_values() -> None:
    """A sum of these overflows to inf; the check must not call them non-finite."""
    row = np.full(81, 1.7e308)
    row[::2] = -1.7e308
    row[5] = 5e-324                                  # and a subnormal
    assert first_non_finite(row, np.zeros(81)) is None
    assert first_non_finite(np.zeros(81), np.zeros(81)) is None


def test_port_on_a_slice_writes_into_it() -> None:
    latest = np.zeros(10)
    port = RealPort([7, 8, 9], latest[4:7])
    port.buffer[1] = 2.5                               # what fmi2GetReal does through the pointer
    assert latest[5] == 2.5 and port.values[1] == 2.5
    with pytest.raises(ValueError, match="contiguous float64"):
        RealPort([1, 2], latest[::2][:2])
    with pytest.raises(ValueError, match="contiguous float64"):
        RealPort([1, 2], np.zeros(2, dtype=np.float32))


KEPT = r'''
import json, os, sys
from pathlib import Path
from subjugator.engine import CoSimulation
from subjugator.engine import fmu_instance
from subjugator.ssp import read_ssd
system, kept = read_ssd(Path(sys.argv[1])), Path(sys.argv[2])
def run():
    result = CoSimulation(system, stop_time=2.0).run()
    assert result.ok, result.error
    return result.data.tobytes().hex()
def folders():
    return sorted(p.name for p in kept.iterdir()) if kept.is_dir() else []
first = run()
fmu_instance.keep_unzipped(kept)
second, after_second = run(), folders()
third, after_third = run(), folders()
print(json.dumps({"same": first == second == third, "second": after_second, "third": after_third}))
'''


def test_kept_unzipped_fmus_are_unzipped_once_and_give_the_same_run(tmp_path: Path, paper_system: Path) -> None:
    """keep_unzipped() (a sweep's run processes): the next run reuses the folders, one per
    component, instead of unzipping again; the runs' results are the same bytes."""
    kept = tmp_path / "kept"
    done = subprocess.run([sys.executable, "-c", KEPT, str(paper_system), str(kept)], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    found = json.loads(done.stdout.strip().splitlines()[-1])
    assert found["same"]
    assert len(found["second"]) == 4 and found["third"] == found["second"]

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

from orchestration.engine.fmu_instance import RealPort
from orchestration.engine.cosimulation import first_non_finite

REPO = Path(__file__).resolve().parent.parent
STOP = "20"   # s: 2000 steps of the paper scenario, EKF, saturation and noise included

#: One run in a fresh process (a pythonfmu FMU loads once per process): the master as it
#: is ("fast") or with its hooks replaced by the plain per-name transfers ("plain").
DRIVER = r'''
import json, os, sys
import numpy as np
from orchestration.engine.cosimulation import CoSimulation
from orchestration.ssp.structure import read_ssd
from orchestration.paths import PAPER_SYSTEM

class Plain(CoSimulation):
    """Transfers through fmpy's generic getReal/setReal, by name; a row built value by value."""
    def _wire(self):
        super()._wire()
        self.values = {}
    def _read_outputs(self, name):
        instance, names = self.instances[name], self.output_names[name]
        got = instance.slave.getReal([instance.variables[n].valueReference for n in names])
        self.values.update({(name, n): v for n, v in zip(names, got)})
    def _transfer_inputs(self, name):
        links = [c for c in self.system.connections if c.end_element == name]
        if links:
            instance = self.instances[name]
            instance.slave.setReal([instance.variables[c.end_connector].valueReference for c in links],
                                   [self.values[(c.start_element, c.start_connector)] for c in links])
    def _record(self, row, time):
        row[:] = [time] + [self.values[(n, v)] for n in self.order for v in self.output_names[n]]
        assert np.all(np.isfinite(row)), "non-finite value"

kind, algorithm, stop, out = sys.argv[1:]
simulation = (CoSimulation if kind == "fast" else Plain)(read_ssd(PAPER_SYSTEM), algorithm=algorithm,
                                                         stop_time=float(stop))
result = simulation.run()
np.save(out, result.data)
print(json.dumps({"ok": result.ok, "error": str(result.error), "columns": result.columns}))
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

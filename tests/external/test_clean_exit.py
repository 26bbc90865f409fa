"""Every FMU starts and leaves cleanly, many times over, in fmpy's command line and in C hosts.

pythonfmu 0.7.0's binary reset its interpreter state twice at process exit, the
second time in freed memory (valgrind: invalid read in finalizePythonInterpreter).
glibc then aborted some runs *after* a complete result ("corrupted double-linked
list", exit -6/134): 1 or 2 in 50 `fmpy simulate` runs per FMU, 16 in 60 for the PD
with output names of 15-17 and 24-34 characters, 17 in 39 in the reported folder.
Which run aborted depended on the heap layout, so on the working folder and the
length of the output file's name.  Our wrapper (orchestration/build/native) has no
exit-time code, and no host needs a work-around any more (docs/c_hosts.md).

Each FMU of build/fmus is run here

* by ``fmpy simulate`` (the venv's console script), in three kinds of working folder
  in turn: the folder holding the FMU (given by its bare file name), an empty folder
  (the FMU by absolute path), and a nested folder with a space in its path (the FMU
  by relative path); with output file names of 1 to 40 characters, and ten of the
  lengths that crashed pythonfmu's binary most (15-17, 24-33) a second time.
  Pass: exit 0, nothing on stderr, a complete CSV (every output, rows up to the
  stop time).  The HIL proxy gets, here and below, its stand-in board's port
  and max_miss_share = 1 (deadline misses counted, never failing a run); the ROS 2
  proxy its stand-in node's DDS domain (on the loopback) and the same max_miss_share;
* by a C host without LD_PRELOAD, PYTHONPATH or PYTHONHOME: our fmu_host
  (tests/c/fmu_host.c) for the FMUs it can drive (it sets only Reals, so it cannot
  give the HIL proxy its board's port, nor the ROS 2 proxy its node's domain), and
  fmi_script (tests/c/fmi_script.c) for every FMU, which gives the proxies the port or
  the domain with fmi2SetInteger.  fmi_script ends with exit(), so the libraries'
  exit-time code runs (fmu_host ends with _exit(), which skips it).  Pass: exit 0,
  every call OK, the rows printed.

How many times.  Every FMU holds the same wrapper binary (orchestration/build/native,
byte for byte), so the exit path that crashed is one code for all of them; what differs
is the Python each one loads.  The full matrix, ``RUNS`` (50) runs of each host, is
run on the FMU that crashed most (``FULL_MATRIX``: the PD, 16 in 60) and, with
``pytest --exhaustive-exit`` (``make test-exit``), on every FMU.  The others get
``SAMPLED_RUNS`` (12) runs of each host: every folder kind three times or more, with the
ten name lengths that crashed most and the shortest and longest names.  Simulations are
short (``STOP_TIME``): the point is start-up and exit.  The runs of one test go
``WORKERS`` at a time.
"""
from __future__ import annotations

import csv
import math
import os
import shutil
import subprocess
import sys
import zipfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Callable

import pytest
from fmpy import read_model_description

from c_fmu import build_host, build_script_host
from helpers import abort_text, hil_board, ros2_node

from subjugator.catalog import FMU_SOURCES
from subjugator.paths import FMU_DIRECTORY, REPO
from subjugator.process import subjugator_command

RUNS = 50
#: Runs of each host on an FMU outside FULL_MATRIX: the first SAMPLED_RUNS of SAMPLED_ORDER.
SAMPLED_RUNS = 12
WORKERS = 2
STOP_TIME = 0.1            # s: 10 communication steps of 10 ms
STEPS = 10
NAMES = sorted(p.stem for p in FMU_DIRECTORY.glob("*.fmu"))
HIL = "SubjugatorHILProxy"
ROS2 = "SubjugatorROS2Proxy"
#: Output file name lengths of the fmpy runs: 1 to 40, then those that crashed most again.
LENGTHS = [*range(1, 41), 15, 16, 17, 24, 26, 27, 28, 30, 32, 33]
#: The FMU of the reported crash (16 aborts in 60 runs), run the full matrix every time.
FULL_MATRIX = ("SubjugatorPD",)
#: The sampled runs: indices into LENGTHS (the run's folder kind is its index mod 3), the
#: second runs of the ten lengths that crashed most, then the shortest and longest names.
SAMPLED_ORDER = [*range(40, 50), 0, 39]
FOLDERS = ("fmu's folder", "empty folder", "nested folder")
#: The venv's fmpy command line (fmpy 0.3.32 has no fmpy.command package; `python -m fmpy.cli` is the same).
FMPY = Path(sys.executable).parent / "fmpy"


def test_the_runs_cover_every_fmu_and_the_names_that_crashed() -> None:
    assert NAMES == sorted(s.model_identifier for s in FMU_SOURCES) and HIL in NAMES
    assert len(LENGTHS) == RUNS and set(LENGTHS) == set(range(1, 41))
    assert FMPY.is_file()
    sampled = SAMPLED_ORDER[:SAMPLED_RUNS]
    assert len(set(sampled)) == SAMPLED_RUNS and {15, 16, 17, 1, 40} <= {LENGTHS[r] for r in sampled}
    assert {r % len(FOLDERS) for r in sampled} == set(range(len(FOLDERS)))


@pytest.fixture
def runs(request, identifier: str) -> list[int]:
    """The runs of ``identifier`` in this session: all RUNS of the full matrix, or the sample."""
    if identifier in FULL_MATRIX or request.config.getoption("exhaustive_exit"):
        return list(range(RUNS))
    return SAMPLED_ORDER[:SAMPLED_RUNS]


def output_name(identifier: str, length: int, run: int) -> str:
    """A name of exactly ``length`` characters for run ``run``, unique within one FMU's runs:
    ``SubjugatorSMC.csv`` cut or padded (17 characters: the reported case), or for a
    second run of a length, another stem."""
    stem = identifier if LENGTHS.index(length) == run else f"r{run}_{identifier}"
    if length < 5:
        return (stem * 2)[:length]
    stem = stem[:length - 4]
    return stem + "_" * (length - 4 - len(stem)) + ".csv"


def run_all(runs: list, one: Callable) -> list[str]:
    """``one(run)`` for every run, ``WORKERS`` at a time; the failures' descriptions."""
    with ThreadPoolExecutor(WORKERS) as pool:
        return [failure for failure in pool.map(one, runs) if failure]


def c_host_environment() -> dict[str, str]:
    """This environment without anything that tells a C host where Python or the venv is."""
    venv_bin = str(Path(sys.executable).parent)
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    environment["PATH"] = os.pathsep.join(p for p in environment.get("PATH", "").split(os.pathsep)
                                          if p and p != venv_bin)
    return environment


@pytest.fixture(scope="module")
def board() -> int:
    with hil_board() as port:
        yield port


@pytest.fixture(scope="module")
def node() -> int:
    with ros2_node() as domain:
        yield domain


@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("hosts")
    return {"fmu_host": build_host(root), "fmi_script": build_script_host(root)}


class Unzipped:
    def __init__(self, fmu: Path, directory: Path) -> None:
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(directory)
        self.directory = directory
        self.description = read_model_description(str(directory / "modelDescription.xml"), validate=False)
        self.identifier = self.description.coSimulation.modelIdentifier
        variables = self.description.modelVariables
        self.vr = {v.name: v.valueReference for v in variables}
        self.real_outputs = [v.valueReference for v in variables if v.causality == "output" and v.type == "Real"]


# ------------------------------------------------------------------ fmpy simulate
@pytest.mark.parametrize("identifier", NAMES)
def test_fmpy_simulate_always_exits_cleanly(identifier: str, runs: list[int], tmp_path: Path, board: int,
                                            node: int) -> None:
    source = FMU_DIRECTORY / f"{identifier}.fmu"
    outputs = [v.name for v in read_model_description(str(source), validate=False).modelVariables
               if v.causality == "output"]
    own = tmp_path / "fmus"
    own.mkdir()
    shutil.copy2(source, own / source.name)          # the FMU's own folder, outside build/
    # The HIL proxy: its stand-in board's port, and max_miss_share = 1 so that deadlines
    # missed on a busy machine are counted and cannot fail a run that is about exiting.
    start_values = ["--start-values", "port", str(board), "max_miss_share", "1"] if identifier == HIL else \
        ["--start-values", "domain_id", str(node), "max_miss_share", "1"] if identifier == ROS2 else []

    def one(run: int) -> str | None:
        kind = FOLDERS[run % len(FOLDERS)]
        if kind == "fmu's folder":
            cwd, fmu = own, source.name
        elif kind == "empty folder":
            cwd, fmu = tmp_path / f"empty{run}", str(source)
        else:
            cwd = tmp_path / "nested" / f"run {run}" / "a" / "b"
            fmu = os.path.relpath(own / source.name, cwd)
        cwd.mkdir(parents=True, exist_ok=True)
        name = output_name(identifier, LENGTHS[run], run)
        done = subprocess.run([str(FMPY), "simulate", fmu, "--output-file", name, "--stop-time", str(STOP_TIME),
                               *start_values], cwd=cwd, capture_output=True, text=True, timeout=120)
        where = f"run {run} in the {kind}, output {name!r} ({len(name)} characters)"
        if done.returncode != 0 or done.stderr.strip():
            crash = abort_text(done.stderr)
            return f"{where}: exit {done.returncode}{' (abort)' if crash else ''}: {done.stderr.strip()[-500:]}"
        return csv_problem(cwd / name, outputs, where)

    failures = run_all(runs, one)
    assert not failures, f"{len(failures)} of {len(runs)} runs failed:\n" + "\n".join(failures)


def csv_problem(path: Path, outputs: list[str], where: str) -> str | None:
    """What is wrong with fmpy's result file (None: complete)."""
    if not path.is_file():
        return f"{where}: no result file"
    with path.open() as handle:
        rows = list(csv.reader(handle))
    if not rows or rows[0][0] != "time" or set(rows[0][1:]) != set(outputs):
        return f"{where}: header {rows[:1]}"
    data = rows[1:]
    if not data or any(len(r) != len(rows[0]) for r in data):
        return f"{where}: {len(data)} rows, not all of {len(rows[0])} columns"
    try:
        times = [float(r[0]) for r in data]
        [float(x) for r in data for x in r]
    except ValueError as error:
        return f"{where}: {error}"
    if times[0] != 0.0 or not math.isclose(times[-1], STOP_TIME) or len(data) != STEPS + 1:
        return f"{where}: {len(data)} rows from {times[0]} to {times[-1]} s"
    return None


# ------------------------------------------------------------------ C hosts
@pytest.mark.parametrize("identifier", [n for n in NAMES if n not in (HIL, ROS2)])
def test_fmu_host_without_preload_or_pythonpath_always_exits_cleanly(identifier: str, runs: list[int],
                                                                       tmp_path: Path, hosts) -> None:
    """fmu_host can only set Reals, so it cannot give the HIL proxy its board's port, nor the
    ROS 2 proxy its node's domain (fmi_script below runs both)."""
    fmu = Unzipped(FMU_DIRECTORY / f"{identifier}.fmu", tmp_path / identifier)
    shown = fmu.real_outputs[:4]
    command = [str(hosts["fmu_host"]), str(fmu.directory), fmu.identifier, fmu.description.guid, "0.01",
               str(STEPS), *map(str, shown)]
    environment = c_host_environment()

    def one(run: int) -> str | None:
        done = subprocess.run(command, capture_output=True, text=True, timeout=60, env=environment, cwd=tmp_path)
        rows = done.stdout.splitlines()
        if done.returncode != 0 or abort_text(done.stderr):
            return f"run {run}: exit {done.returncode}: {done.stderr.strip()[-500:]}"
        if rows[0] != ",".join(["time", *map(str, shown)]) or len(rows) != 3 \
                or not math.isclose(float(rows[-1].split(",")[0]), STOP_TIME):
            return f"run {run}: output {rows}"
        return None

    failures = run_all(runs, one)
    assert not failures, f"{len(failures)} of {len(runs)} runs failed:\n" + "\n".join(failures)


@pytest.mark.parametrize("identifier", NAMES)
def test_script_host_ending_with_exit_always_exits_cleanly(identifier: str, runs: list[int], tmp_path: Path,
                                                           hosts, board: int, node: int) -> None:
    fmu = Unzipped(FMU_DIRECTORY / f"{identifier}.fmu", tmp_path / identifier)
    port = ["int", f"{fmu.vr['port']}={board}", "real", f"{fmu.vr['max_miss_share']}=1"] if identifier == HIL else \
        ["int", f"{fmu.vr['domain_id']}={node}", "real", f"{fmu.vr['max_miss_share']}=1"] if identifier == ROS2 else []
    command = [str(hosts["fmi_script"]), "-q", str(fmu.directory), fmu.identifier, fmu.description.guid,
               "setup", *port, "enter", "exit", "steps", str(STEPS), "0.01",
               "getreal", str(fmu.real_outputs[0]), "term", "free"]
    expected = [("fmi2Instantiate", "ok"), ("fmi2SetupExperiment", "0"),
                *([("fmi2SetInteger", "0"), ("fmi2SetReal", "0")] if port else []),
                ("fmi2EnterInitializationMode", "0"), ("fmi2ExitInitializationMode", "0"), ("fmi2DoStep*", "0"),
                ("fmi2GetReal", "0"), ("fmi2Terminate", "0"), ("fmi2FreeInstance", "done")]
    environment = c_host_environment()

    def one(run: int) -> str | None:
        done = subprocess.run(command, capture_output=True, text=True, timeout=60, env=environment, cwd=tmp_path)
        calls = [tuple(line.split()[1:3]) for line in done.stdout.splitlines() if line.startswith("CALL ")]
        if done.returncode != 0 or abort_text(done.stderr) or calls != expected:
            return f"run {run}: exit {done.returncode}, calls {calls}: {done.stdout[-300:]}{done.stderr.strip()[-500:]}"
        return None

    failures = run_all(runs, one)
    assert not failures, f"{len(failures)} of {len(runs)} runs failed:\n" + "\n".join(failures)

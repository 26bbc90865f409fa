"""Our pythonfmu FMUs loaded and stepped by a host that is not Python.

tests/c/fmu_host.c is built here with the system's C compiler against
fmpy's FMI 2.0 headers, and runs each FMU of build/fmus/ (unzipped) in its
own process, with nothing set up: no libpython preloaded, no PYTHONPATH, the
venv's bin/ not on PATH.  Our wrapper (orchestration/build/native) loads
libpython itself and starts the interpreter as the venv's python, so that it
imports the venv's pinned numpy (docs/c_hosts.md).  pythonfmu 0.7.0's own
binary needed libpython preloaded and PYTHONPATH; that old recipe still works
and is run too.  The printed outputs are checked against what each block must
compute.  tests/external/test_clean_exit.py runs each FMU many times over.
"""
from __future__ import annotations

import csv
import io
import math
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from c_fmu import build_host, libpython, site_packages
from helpers import abort_text
from subjugator.paths import FMU_DIRECTORY

STEP = 0.01   # s, the paper's communication step
STATE = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "roll", "pitch", "yaw")


class Unzipped:
    """One FMU unzipped for the C host, with its modelDescription read by fmpy."""

    def __init__(self, fmu: Path, root: Path) -> None:
        self.directory = root / fmu.stem
        with zipfile.ZipFile(fmu) as archive:
            archive.extractall(self.directory)
        self.description = read_model_description(str(self.directory / "modelDescription.xml"))
        self.identifier = self.description.coSimulation.modelIdentifier
        self.variables = {v.name: v for v in self.description.modelVariables}

    def vr(self, name: str) -> int:
        return self.variables[name].valueReference

    def start(self, name: str) -> float:
        return float(self.variables[name].start)


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    return build_host(tmp_path_factory.mktemp("c_host"))


@pytest.fixture(scope="module")
def fmus(tmp_path_factory) -> dict[str, Unzipped]:
    root = tmp_path_factory.mktemp("unzipped")
    names = ("SubjugatorGuidance", "SubjugatorSMC", "SubjugatorPlant", "SubjugatorEKF")
    return {n: Unzipped(FMU_DIRECTORY / f"{n}.fmu", root) for n in names}


def host_environment(preload: str = "none") -> dict[str, str]:
    """Nothing that tells the host where Python or the venv is: no LD_PRELOAD, PYTHONPATH,
    PYTHONHOME or VIRTUAL_ENV, and the venv's bin/ off PATH.  ``preload`` "LD_PRELOAD" or
    "-l": pythonfmu's old recipe, libpython preloaded (by the loader or by the host) and
    PYTHONPATH at the venv's site-packages."""
    venv_bin = str(Path(sys.executable).parent)
    environment = {k: v for k, v in os.environ.items()
                   if k not in ("LD_PRELOAD", "PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")}
    environment["PATH"] = os.pathsep.join(p for p in environment.get("PATH", "").split(os.pathsep)
                                          if p and p != venv_bin)
    if preload != "none":
        environment["PYTHONPATH"] = str(site_packages())
    if preload == "LD_PRELOAD":
        environment["LD_PRELOAD"] = str(libpython())
    return environment


def run_host(host: Path, fmu: Unzipped, steps: int, outputs: list[str], *,
             sets: dict[str, float] | None = None, every: int = 0, preload: str = "none",
             extra: tuple[str, ...] = ()) -> tuple[dict[str, np.ndarray], str]:
    """Run the C host on ``fmu`` in a new process; its CSV as arrays by variable name."""
    command = [str(host)]
    if preload == "-l":
        command += ["-l", str(libpython())]
    if every:
        command += ["-e", str(every)]
    for name, value in (sets or {}).items():
        command += ["-s", f"{fmu.vr(name)}={value!r}"]
    command += [*extra, str(fmu.directory), fmu.identifier, fmu.description.guid, repr(STEP),
                str(steps), *(str(fmu.vr(n)) for n in outputs)]
    done = subprocess.run(command, capture_output=True, text=True, timeout=60,
                          env=host_environment(preload))
    assert done.returncode == 0, f"fmu_host exited with {done.returncode}:\n{done.stderr}"
    assert not abort_text(done.stderr), done.stderr
    rows = list(csv.reader(io.StringIO(done.stdout)))
    assert rows[0] == ["time"] + [str(fmu.vr(n)) for n in outputs]
    table = np.array(rows[1:], dtype=float)
    columns = {"time": table[:, 0]}
    columns.update({n: table[:, 1 + i] for i, n in enumerate(outputs)})
    return columns, done.stderr


def at(columns: dict[str, np.ndarray], name: str, time: float) -> float:
    index = int(np.argmin(np.abs(columns["time"] - time)))
    assert abs(columns["time"][index] - time) < 1e-9, f"no row at t = {time} s"
    return float(columns[name][index])


def test_our_wrapper_needs_neither_preload_nor_pythonpath(host, fmus):
    """pythonfmu's own binary left every Py* symbol to the host (undefined symbol: _Py...);
    our wrapper (orchestration/build/native) loads libpython and finds the venv itself."""
    guidance = fmus["SubjugatorGuidance"]
    done = subprocess.run([str(host), str(guidance.directory), guidance.identifier,
                           guidance.description.guid, "0.01", "1", str(guidance.vr("x_d"))],
                          capture_output=True, text=True, timeout=60, env=host_environment())
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1].split(",")[1] != ""


@pytest.mark.parametrize("preload", ["none", "LD_PRELOAD", "-l"])
def test_guidance_follows_the_circle(host, fmus, preload):
    guidance = fmus["SubjugatorGuidance"]
    # The paper's circle (IV.B): 12 m diameter, 4 m deep, three laps in 300 s.
    assert (guidance.start("radius"), guidance.start("depth"), guidance.start("period")) == (6.0, 4.0, 100.0)
    names = ["x_d", "y_d", "z_d", "yaw_d", "x_d_dot", "y_d_dot", "x_d_ddot"]
    columns, _ = run_host(host, guidance, 100, names, every=50, preload=preload)
    assert list(columns["time"]) == pytest.approx([0.0, 0.5, 1.0], abs=1e-12)
    omega = 2.0 * math.pi / 100.0
    assert at(columns, "x_d", 0.0) == pytest.approx(6.0, abs=1e-12)
    assert at(columns, "x_d", 1.0) == pytest.approx(6.0 * math.cos(omega), abs=1e-12)
    assert at(columns, "y_d", 1.0) == pytest.approx(6.0 * math.sin(omega), abs=1e-12)
    assert at(columns, "z_d", 1.0) == pytest.approx(4.0, abs=1e-12)
    assert at(columns, "yaw_d", 1.0) == pytest.approx(omega + math.pi / 2, abs=1e-12)
    assert at(columns, "x_d_dot", 1.0) == pytest.approx(-6.0 * omega * math.sin(omega), abs=1e-12)
    assert at(columns, "y_d_dot", 1.0) == pytest.approx(6.0 * omega * math.cos(omega), abs=1e-12)
    assert at(columns, "x_d_ddot", 1.0) == pytest.approx(-6.0 * omega ** 2 * math.cos(omega), abs=1e-12)


def test_embedded_interpreter_imports_the_venvs_numpy(host, fmus):
    """With no PYTHONPATH and the venv's bin/ off PATH, the interpreter the wrapper starts
    still imports the venv's pinned numpy (it is started as the venv's python)."""
    guidance = fmus["SubjugatorGuidance"]
    _, log = run_host(host, guidance, 1, ["x_d"], extra=("-m",))
    mapped = [line.split("mapped ", 1)[1] for line in log.splitlines() if "fmu_host: mapped " in line]
    assert mapped, log
    assert all(Path(path).is_relative_to(site_packages()) for path in mapped), mapped


def test_plant_under_zero_thrust_stays_at_rest(host, fmus):
    plant = fmus["SubjugatorPlant"]
    columns, _ = run_host(host, plant, 300, list(STATE) + ["z_meas", "yaw_meas"], every=10)
    assert len(columns["time"]) == 31
    for name in STATE:   # neutrally buoyant, no current: nothing moves it
        assert np.all(np.abs(columns[name]) < 1e-12), (name, columns[name])
    # The measurements carry the sensor noise, so they are not all zero, but small.
    assert np.any(columns["z_meas"] != 0.0)
    assert np.all(np.abs(columns["z_meas"]) < 0.5)


def test_plant_under_constant_surge_reaches_its_drag_limited_speed(host, fmus):
    plant = fmus["SubjugatorPlant"]
    thrust = 50.0   # N on each surge motor: tau_u = 100 N (eq 14)
    columns, _ = run_host(host, plant, 2000, list(STATE), every=100,
                          sets={"f_xL": thrust, "f_xR": thrust})
    # Eq 9 in steady surge: drag_u u |u| = tau_u.
    terminal = math.sqrt(2.0 * thrust / plant.start("drag_u"))
    assert at(columns, "u", 20.0) == pytest.approx(terminal, rel=1e-6)
    assert 0.0 < at(columns, "u", 1.0) < at(columns, "u", 2.0) < terminal
    for name in ("v", "w", "p", "q", "r", "y", "z", "roll", "pitch", "yaw"):
        assert np.all(np.abs(columns[name]) < 1e-12), name
    assert terminal * 15.0 < at(columns, "x", 20.0) < terminal * 20.0


def test_smc_pushes_toward_a_waypoint_ahead(host, fmus):
    smc = fmus["SubjugatorSMC"]
    forces = ["f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB"]
    columns, _ = run_host(host, smc, 10, forces + ["s_u", "s_v"], sets={"x_d": 1.0})
    # At rest 1 m behind the waypoint: s_u = lim(lambda_u (x - x_d)) = -lim(lambda_u) (eq 19,
    # lim(v) = v / sqrt(1 + v^2 / V^2) with V the approach speed); the reference acceleration
    # is zero, so K = eta_u (eq 31) and, deep outside the boundary layer, tau_u = +eta_u,
    # split equally between the surge motors (eq 14), each within 107 N.
    lam, speed = smc.start("lambda_u"), smc.start("approach_speed")
    assert at(columns, "s_u", 0.1) == pytest.approx(-lam / math.sqrt(1.0 + (lam / speed) ** 2), abs=1e-12)
    assert at(columns, "s_v", 0.1) == 0.0
    assert at(columns, "f_xL", 0.1) == pytest.approx(smc.start("eta_u") / 2.0, abs=1e-9)
    assert at(columns, "f_xR", 0.1) == pytest.approx(smc.start("eta_u") / 2.0, abs=1e-9)
    for name in forces[2:]:
        assert abs(at(columns, name, 0.1)) < 1e-12, name


def test_ekf_at_rest_stays_at_zero_and_its_position_variance_grows(host, fmus):
    ekf = fmus["SubjugatorEKF"]
    columns, _ = run_host(host, ekf, 300, list(STATE) + ["P_x", "P_z"], every=50)
    for name in STATE:
        assert np.all(np.abs(columns[name]) < 1e-12), name
    # x is not measured (section III): its variance can only grow by dead reckoning.
    assert np.all(np.diff(columns["P_x"]) > 0.0)


def test_ekf_converges_to_a_measured_depth(host, fmus):
    ekf = fmus["SubjugatorEKF"]
    columns, _ = run_host(host, ekf, 300, ["z", "w"], every=50, sets={"z_meas": 1.0})
    depth = columns["z"]
    assert depth[0] == 0.0
    assert np.all(np.diff(depth) > 0.0) and np.all(depth <= 1.0)
    assert at(columns, "z", 3.0) == pytest.approx(1.0, abs=1e-3)

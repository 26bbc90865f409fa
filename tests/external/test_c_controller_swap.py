"""A controller written in C swapped into the loop.

tests/c/pd_controller_fmu/ is built here with the system's C compiler into
SubjugatorCPD.fmu.  It must offer exactly the controller role's interface,
pass `fmpy validate`, compute the PD law of its header comment with the
vehicle constants of fmus/common/vehicle.py, and close the loop of both
system files through `subjugator run --replace controller=...`.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description

from c_fmu import PD_IDENTIFIER, build_pd_fmu
from subjugator.fmus.common.kinematics import euler_rate_map_inverse, rotation_body_to_ned, wrap_angle
from subjugator.fmus.common.vehicle import NOMINAL, allocation_matrix, mass_matrix_diagonal
from subjugator.engine.fmu_instance import FmuInstance
from subjugator.errors import CoSimulationError
from subjugator.paths import FMU_DIRECTORY, REPO
from subjugator.process import subjugator_command
from helpers import FULL_RATE_CSV_RUN

SMC_FMU = FMU_DIRECTORY / "SubjugatorSMC.fmu"
#: The design of pd_controller.c: closed-loop natural frequency per DOF, rad/s.
NATURAL_FREQUENCY = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
#: The circle of the paper's scenario (IV.B): 6 m radius, 100 s per lap.
RADIUS, PERIOD = 6.0, 100.0


@pytest.fixture(scope="module")
def pd_fmu(tmp_path_factory) -> Path:
    return build_pd_fmu(tmp_path_factory.mktemp("c_pd"))


def interface(path: Path) -> list[tuple[str, str, str, str | None]]:
    """(name, causality, variability, unit) of every input and output, in order."""
    description = read_model_description(str(path))
    return [(v.name, v.causality, v.variability, v.unit) for v in description.modelVariables
            if v.causality in ("input", "output")]


def test_fmpy_validate_is_clean(pd_fmu):
    done = subprocess.run([sys.executable, "-m", "fmpy.cli", "validate", str(pd_fmu)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "No problems found" in done.stdout


def test_interface_is_exactly_the_controller_role(pd_fmu):
    """The role's variables, in order; the shipped controllers' optional ``effectiveness_*``
    inputs (the QP allocation's motor limits, connected in realistic_fdi.ssd only) aside."""
    ours = interface(pd_fmu)
    assert ours == [v for v in interface(SMC_FMU) if not v[0].startswith("effectiveness_")]
    assert len(ours) == 42
    assert len(read_model_description(str(pd_fmu)).modelVariables) == 42   # nothing else
    assert read_model_description(str(pd_fmu)).coSimulation.modelIdentifier == PD_IDENTIFIER


def expected_pd(state: np.ndarray, pose_d: np.ndarray, rate_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The law of pd_controller.c, from the repo's own kinematics and vehicle model."""
    phi, theta, psi = state[9:12]
    error = state[6:12] - pose_d
    error[3:] = wrap_angle(error[3:])
    rotation_t = rotation_body_to_ned(phi, theta, psi).T
    t_inverse = euler_rate_map_inverse(phi, theta)
    pose_error = np.concatenate((rotation_t @ error[:3], t_inverse @ error[3:]))
    velocity_error = state[:6] - np.concatenate((rotation_t @ rate_d[:3], t_inverse @ rate_d[3:]))
    mass = mass_matrix_diagonal(NOMINAL)
    kp, kd = mass * NATURAL_FREQUENCY ** 2, 2.0 * mass * NATURAL_FREQUENCY
    s = velocity_error + kp / kd * pose_error
    forces = np.linalg.solve(allocation_matrix(NOMINAL), -kd * s)
    return np.clip(forces, -NOMINAL.thrust_max, NOMINAL.thrust_max), s


@contextmanager
def initialized(fmu: Path, tmp_path: Path):
    """The C FMU instantiated and initialized by the master's own FmuInstance.

    In-process is safe here: unlike a pythonfmu FMU, it holds no interpreter."""
    instance = FmuInstance("controller", fmu)
    instance.instantiate()
    try:
        instance.initialize(0.0, 1.0)
        yield instance
    finally:
        instance.release()


def step_once(fmu: Path, tmp_path: Path, values: dict[str, float]) -> dict[str, float]:
    """Set ``values``, do one 10 ms step, return every variable."""
    with initialized(fmu, tmp_path) as instance:
        for name, value in values.items():
            instance.set_value(name, float(value))
        instance.step(0.0, 0.01)
        names = list(instance.variables)
        port = instance.real_port(names)
        instance.read(port)
        return dict(zip(names, port.values.tolist()))


@pytest.mark.parametrize("case", ["small errors, turned vehicle", "saturating error"])
def test_law_matches_the_vehicle_model(pd_fmu, tmp_path, case):
    """Catches drift between the C constants and fmus/common/vehicle.py, and sign errors."""
    rng = np.random.default_rng(4)
    state = np.concatenate((rng.normal(0, 0.05, 6), [5.8, 0.6, 3.9], [0.05, -0.04, 1.4]))
    pose_d = np.array([6.0, 0.5, 4.0, 0.0, 0.0, 1.6])
    rate_d = np.array([-0.05, 0.37, 0.0, 0.0, 0.0, 2 * math.pi / PERIOD])
    if case == "saturating error":
        pose_d[:3] = [-2.0, 9.0, 0.0]
    names = ["u", "v", "w", "p", "q", "r", "x", "y", "z", "roll", "pitch", "yaw"]
    values = dict(zip(names, state))
    values.update(zip(["x_d", "y_d", "z_d", "roll_d", "pitch_d", "yaw_d"], pose_d))
    values.update(zip(["x_d_dot", "y_d_dot", "z_d_dot", "roll_d_dot", "pitch_d_dot", "yaw_d_dot"], rate_d))
    got = step_once(pd_fmu, tmp_path, values)
    forces, s = expected_pd(state, pose_d, rate_d)
    motors = ["f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB"]
    assert [got[m] for m in motors] == pytest.approx(forces, rel=1e-9, abs=1e-9)
    assert [got[f"s_{d}"] for d in "uvwpqr"] == pytest.approx(s, rel=1e-9, abs=1e-12)
    saturated = np.abs(forces) >= NOMINAL.thrust_max
    assert saturated.any() == (case == "saturating error")


def test_non_finite_input_is_refused_with_its_name(pd_fmu, tmp_path):
    with initialized(pd_fmu, tmp_path) as instance:
        with pytest.raises(CoSimulationError) as refused:
            instance.set_value("z", float("nan"))
    assert refused.value.status == "error"
    assert "input z = nan is not a finite number" in str(refused.value)
    assert "controller" in str(refused.value)


def swap_run(pd_fmu: Path, system: str, out: Path) -> dict:
    """``subjugator run`` with the C controller in a new process; its metrics."""
    done = subprocess.run(
        subjugator_command(*FULL_RATE_CSV_RUN, "--system", f"systems/{system}.ssd",
         "--replace", f"controller={pd_fmu}", "--stop-time", "60", "--out", str(out), "--no-plots"),
        cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, f"exit {done.returncode}\n{done.stdout}\n{done.stderr}"
    return json.loads((out / "metrics.json").read_text())


@pytest.mark.parametrize("system", ["truth_feedback", "paper"])
def test_c_controller_closes_the_loop_and_reaches_the_circle(pd_fmu, tmp_path, system):
    metrics = swap_run(pd_fmu, system, tmp_path / system)
    assert metrics["status"] == "ok", metrics
    assert metrics["steps"] == 6000
    assert metrics["order"][:3] == ["guidance", "controller", "plant"]
    assert metrics["final_position_error_m"] < 1.0
    assert metrics["settling_time_s"] is not None and metrics["settling_time_s"] < 20.0
    # A PD has no integral action: it trails the path by the error whose stiffness
    # force balances the surge drag at the path speed (eq 8): kp_u e = drag_u v^2.
    speed = 2.0 * math.pi * RADIUS / PERIOD
    kp_u = mass_matrix_diagonal(NOMINAL)[0] * NATURAL_FREQUENCY[0] ** 2
    lag = NOMINAL.drag[0] * speed ** 2 / kp_u
    assert metrics["final_position_error_m"] == pytest.approx(lag, rel=0.1)
    if system == "paper":     # the EKF, fed the C controller's forces, still tracks the truth
        assert metrics["ekf_xy_error_final_m"] < 0.1

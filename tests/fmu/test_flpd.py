"""The feedback-linearising cascaded PD (fmus/controller/flpd_law.py, flpd_fmu.py): on its
own nominal model it makes the body acceleration what the two loops ask for, its
limiter keeps the direction and differentiates right, and its FMU is the SMC's drop-in."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description

from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics
from subjugator.fmus.controller.flpd_law import K_POSE, K_VELOCITY, CascadedPDController, CascadeGains, limited
from subjugator.fmus.controller.sliding_mode import body_frame_errors
from subjugator.build.fmus import FMU_SOURCES, build_fmu

pytestmark = pytest.mark.fmu


def _law(**limits) -> CascadedPDController:
    return CascadedPDController(NOMINAL, CascadeGains(np.array(K_POSE), np.array(K_VELOCITY), **limits))


def test_the_nominal_model_is_linearised_to_the_loops_acceleration() -> None:
    state = np.array([0.2, -0.1, 0.05, 0.01, -0.02, 0.03, 0.3, -0.2, 4.1, 0.02, -0.01, 0.1])
    pose_d = np.array([0.25, -0.1, 4.0, 0.0, 0.0, 0.15])
    rate_d = np.array([0.1, 0.05, 0.0, 0.0, 0.0, 0.02])
    accel_d = np.array([0.01, -0.02, 0.0, 0.0, 0.0, 0.0])
    law = _law(speed_limit=0.0, rate_limit=0.0)
    forces, inner = law.compute(state, pose_d, rate_d, accel_d)
    assert np.max(np.abs(forces)) < NOMINAL.thrust_max          # no saturation: the law is exact
    model = VehicleDynamics(NOMINAL)
    tau = model.thrust_to_tau(forces)
    nu = state[:6]
    achieved = (tau - model.drag * np.abs(nu) * nu) / model.mass_diagonal
    e = body_frame_errors(state, pose_d, rate_d, accel_d)
    kp, kv = np.array(K_POSE), np.array(K_VELOCITY)
    asked = e.nu_d_dot - kp * e.pose_dot - kv * (e.velocity + kp * e.pose)
    assert achieved == pytest.approx(asked, abs=1e-9)
    assert inner == pytest.approx(e.velocity + kp * e.pose)


def test_limiter_keeps_the_direction_and_its_rate_is_the_derivative() -> None:
    v, v_dot = np.array([3.0, -4.0, 1.0]), np.array([0.3, 0.2, -0.5])
    out, out_dot = limited(v, v_dot, 1.0)
    assert np.linalg.norm(out) == pytest.approx(1.0) and np.cross(out, v) == pytest.approx(np.zeros(3))
    h = 1e-6
    numeric = (limited(v + h * v_dot, v_dot, 1.0)[0] - limited(v - h * v_dot, v_dot, 1.0)[0]) / (2 * h)
    assert out_dot == pytest.approx(numeric, rel=1e-6)
    assert limited(v, v_dot, 10.0)[0] is v


def test_far_from_the_path_the_motors_stay_within_their_limit() -> None:
    forces, _ = _law().compute(np.zeros(12), np.array([50.0, -50.0, 20.0, 0.0, 0.0, 2.0]), np.zeros(6), np.zeros(6))
    assert np.all(np.abs(forces) <= NOMINAL.thrust_max + 1e-9)


def test_flpd_fmu_has_the_smc_fmu_interface_and_moments_first(tmp_path) -> None:
    specs = {s.model_identifier: s for s in FMU_SOURCES}
    ports, allocation = {}, {}
    for name in ("SubjugatorSMC", "SubjugatorFLPD"):
        description = read_model_description(str(build_fmu(specs[name], tmp_path)))
        ports[name] = [(v.name, v.causality, v.unit) for v in description.modelVariables
                       if v.causality in ("input", "output")]
        allocation[name] = next(v.start for v in description.modelVariables if v.name == "allocation")
    assert ports["SubjugatorFLPD"] == ports["SubjugatorSMC"]
    assert int(allocation["SubjugatorFLPD"]) == 2 and int(allocation["SubjugatorSMC"]) == 3

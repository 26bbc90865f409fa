"""The PD baseline of eq 16: its law on the body-frame errors, its saturation,
and that its FMU is a drop-in for the SMC's (same interface)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from fmpy import read_model_description

from subjugator.fmus.common.kinematics import euler_rate_map_inverse, pose_rate, rotation_body_to_ned
from subjugator.fmus.common.vehicle import NOMINAL, THRUST_MAX, allocation_matrix
from subjugator.fmus.controller.pd_law import KD, KP, PDController, PDGains
from subjugator.build.fmus import FMU_SOURCES, build_fmu

B = allocation_matrix(NOMINAL)


def controller(kp=KP, kd=KD, thrust_max: float = 1e12) -> PDController:
    return PDController(PDGains(np.array(kp, float), np.array(kd, float)), thrust_max=thrust_max)


def at_rest(x=0.0, y=0.0, z=0.0, roll=0.0, pitch=0.0, yaw=0.0) -> np.ndarray:
    return np.array([0.0] * 6 + [x, y, z, roll, pitch, yaw])


ZERO = np.zeros(6)


def test_no_error_no_force() -> None:
    state = at_rest(1.0, -2.0, 3.0, 0.1, -0.2, 0.3)
    pose = state[6:].copy()
    forces, s = controller().compute(state, pose, ZERO, ZERO)
    np.testing.assert_allclose(forces, 0.0, atol=1e-12)
    np.testing.assert_allclose(s, 0.0, atol=1e-12)


def test_proportional_action_in_the_body_frame() -> None:
    """At rest, heading east (yaw 90 deg): a desired point 1 m north is 1 m to the
    vehicle's left (port, body -y), so the PD pushes to port: tau_v = -K_p,v * 1 m."""
    state = at_rest(yaw=math.pi / 2)
    pose_d = np.array([1.0, 0.0, 0.0, 0.0, 0.0, math.pi / 2])
    forces, s = controller().compute(state, pose_d, ZERO, ZERO)
    tau = B @ forces
    # Body error x_b = R^T (p - p_d) = R^T [-1, 0, 0] = [0, 1, 0]: the target is at body -y.
    expected = np.zeros(6)
    expected[1] = -KP[1] * 1.0
    np.testing.assert_allclose(tau, expected, atol=1e-9)
    np.testing.assert_allclose(s[1], KP[1] / KD[1] * 1.0)


def test_law_is_kp_e_plus_kd_e_dot() -> None:
    """tau = -(K_p x_b + K_d x_b_dot) = -K_d s for random states; x_b_dot is checked
    against a finite difference of x_b along the true motion."""
    rng = np.random.default_rng(7)
    kp = rng.uniform(10, 300, 6)
    kd = rng.uniform(5, 200, 6)
    law = controller(kp, kd)
    for _ in range(20):
        state = np.concatenate((rng.uniform(-0.5, 0.5, 6), rng.uniform(-5, 5, 3),
                                rng.uniform(-0.6, 0.6, 3)))
        pose_d = np.concatenate((rng.uniform(-5, 5, 3), rng.uniform(-0.6, 0.6, 3)))
        rate_d = rng.uniform(-0.3, 0.3, 6)
        forces, s = law.compute(state, pose_d, rate_d, ZERO)
        tau = B @ forces

        def body_error(h: float) -> np.ndarray:
            eta = state[6:] + h * pose_rate(state[6:], state[:6])
            x_d = pose_d + h * rate_d
            e = eta - x_d
            rotation = rotation_body_to_ned(*eta[3:])
            return np.concatenate((rotation.T @ e[:3], euler_rate_map_inverse(eta[3], eta[4]) @ e[3:]))

        h = 1e-6
        x_b = body_error(0.0)
        x_b_dot = (body_error(h) - body_error(-h)) / (2 * h)
        np.testing.assert_allclose(tau, -(kp * x_b + kd * x_b_dot), rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(tau, -kd * s, rtol=1e-9, atol=1e-9)


def test_motor_forces_saturate_at_107_n() -> None:
    forces, _ = controller(thrust_max=THRUST_MAX).compute(
        at_rest(), np.array([50.0, -50.0, 20.0, 0.0, 0.0, 2.0]), ZERO, ZERO)
    assert np.max(np.abs(forces)) == pytest.approx(THRUST_MAX)
    assert np.all(np.abs(forces) <= THRUST_MAX)


def test_pd_fmu_has_the_smc_fmu_interface(tmp_path) -> None:
    """Drop-in: the same inputs and outputs, names, order and units."""
    specs = {s.model_identifier: s for s in FMU_SOURCES}
    ports = {}
    for name in ("SubjugatorSMC", "SubjugatorPD"):
        description = read_model_description(str(build_fmu(specs[name], tmp_path)))
        ports[name] = [(v.name, v.causality, v.unit) for v in description.modelVariables
                       if v.causality in ("input", "output")]
    # 18 reference + 12 state in; 6 forces + 6 s out; 6 motor effectiveness in (the QP's box)
    assert len(ports["SubjugatorPD"]) == 30 + 12 + 6
    assert ports["SubjugatorPD"] == ports["SubjugatorSMC"]

"""The sliding-mode controller of eqs 17-33: the Lyapunov (sliding) condition
and the switching function.

Eq 24 asks V_dot = s' M s_dot < 0; with K = F + eta (eq 31) the design gives,
for every component outside the boundary layer,

    s_i M_i s_dot_i <= -eta_i |s_i|                                  (eq 33)

as long as the true hydrodynamics are within the uncertainty bound of the
nominal ones.  s_dot is measured here, not taken from the controller: the
true vehicle is stepped forward and back in time with the controller's
forces held, the reference moves along its own rate, and s is recomputed.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from subjugator.fmus.common import vehicle
from subjugator.fmus.common.vehicle import VehicleDynamics, mass_matrix_diagonal
from helpers import rk4_step
from subjugator.fmus.controller.sliding_mode import (ETA, LAMBDA, PHI, UNCERTAINTY_BOUND,
                                          SlidingModeController, SlidingModeGains, saturation,
                                          switching)

#: Thrust limit high enough never to act: eq 33 is a statement about the
#: unsaturated control law.
UNLIMITED = dataclasses.replace(vehicle.NOMINAL, thrust_max=1e12)
DT = 1e-4


def default_gains(**changes: object) -> SlidingModeGains:
    gains = SlidingModeGains(lam=np.array(LAMBDA), eta=np.array(ETA), phi=np.array(PHI),
                             uncertainty_bound=UNCERTAINTY_BOUND)
    return dataclasses.replace(gains, **changes)


def random_case(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A state and a reference (pose, rate, acceleration) with errors large enough
    that most components of s are outside the boundary layer.  Pitch stays within
    60 deg of level and angle errors within +-2.5 rad (no wrap inside +-DT)."""
    state = np.empty(12)
    state[:6] = rng.uniform(-1.0, 1.0, 6) * [1.0, 1.0, 1.0, 0.5, 0.5, 0.5]
    state[6:9] = rng.uniform(-10.0, 10.0, 3)
    state[9] = rng.uniform(-math.pi, math.pi)
    state[10] = rng.uniform(-1.0, 1.0)
    state[11] = rng.uniform(-math.pi, math.pi)
    pose_d = np.empty(6)
    pose_d[:3] = state[6:9] - rng.uniform(-5.0, 5.0, 3)
    pose_d[3:] = state[9:] - rng.uniform(-2.5, 2.5, 3)
    pose_d[4] = float(np.clip(pose_d[4], -1.0, 1.0))
    rate_d = rng.uniform(-1.0, 1.0, 6) * [1.0, 1.0, 1.0, 0.3, 0.3, 0.3]
    acceleration_d = rng.uniform(-0.5, 0.5, 6) * [1.0, 1.0, 1.0, 0.2, 0.2, 0.2]
    return state, pose_d, rate_d, acceleration_d


def sliding_rate(controller: SlidingModeController, truth: VehicleDynamics, state: np.ndarray,
                 pose_d: np.ndarray, rate_d: np.ndarray, acceleration_d: np.ndarray,
                 dt: float = DT) -> tuple[np.ndarray, np.ndarray]:
    """s(0) and a central-difference s_dot(0) for the true vehicle under the
    controller's (held) forces and a reference moving with constant acceleration."""
    forces, s0 = controller.compute(state, pose_d, rate_d, acceleration_d)
    tau = truth.thrust_to_tau(forces)
    s_at = {}
    for h in (dt, -dt):
        x = rk4_step(lambda z: truth.derivative(z, tau), state, h)
        pose = pose_d + rate_d * h + 0.5 * acceleration_d * h * h
        rate = rate_d + acceleration_d * h
        s_at[h] = controller.compute(x, pose, rate, acceleration_d)[1]
    return s0, (s_at[dt] - s_at[-dt]) / (2.0 * dt)


@pytest.mark.parametrize("approach", [(0.0, 0.0), (2.0, 0.0), (0.5, 0.3)])
def test_sliding_condition_on_the_nominal_model(approach) -> None:
    """True = nominal: M s_dot = -K sat(s / phi) exactly, so every component obeys
    s_i M_i s_dot_i <= -eta_i |s_i| min(1, |s_i| / phi_i) (eq 33, and its boundary-layer
    version), and V_dot = s' M s_dot < 0; with or without the limit on the approach
    speed and rate (lim of eq 19), whose rate the equivalent control includes."""
    phi = np.full(6, 0.02)          # thin, so that the reaching phase is exercised
    controller = SlidingModeController(
        UNLIMITED, default_gains(approach_speed=approach[0], approach_rate=approach[1], phi=phi))
    truth = VehicleDynamics(UNLIMITED)
    m = mass_matrix_diagonal(UNLIMITED)
    eta = np.array(ETA)
    rng = np.random.default_rng(7)
    outside_seen = 0
    for _ in range(300):
        case = random_case(rng)
        s, s_dot = sliding_rate(controller, truth, *case)
        power = s * m * s_dot
        bound = -eta * np.abs(s) * np.minimum(1.0, np.abs(s) / phi)
        assert np.all(power <= 0.999 * bound + 1e-9), (power, bound)
        assert power.sum() < 0.0
        outside = np.abs(s) > phi
        outside_seen += int(outside.sum())
        # Outside the layer the sum of eq 32-33 holds with the whole eta.
        assert power[outside].sum() <= -0.999 * (eta * np.abs(s))[outside].sum() + 1e-9
    assert outside_seen > 0.8 * 300 * 6    # the test exercised the reaching phase


@pytest.mark.parametrize("hydro_scale, bound", [(0.0, UNCERTAINTY_BOUND), (0.5, UNCERTAINTY_BOUND),
                                                (2.0, UNCERTAINTY_BOUND), (4.0, 3.0)])
def test_sliding_condition_with_uncertain_hydrodynamics(hydro_scale: float, bound: float) -> None:
    """True added mass and drag = hydro_scale x nominal, with |hydro_scale - 1| <= the
    uncertainty bound: F of eq 31 covers the model error, so outside the boundary
    layer s_i M_i s_dot_i <= -eta_i |s_i| still holds with the TRUE M (eqs 29-33).
    (The default bound covers 0-2 x nominal; 4 x needs a bound of 3.)"""
    assert abs(hydro_scale - 1.0) <= bound
    controller = SlidingModeController(UNLIMITED, default_gains(uncertainty_bound=bound))
    true_params = UNLIMITED.scaled(hydro_scale)
    truth = VehicleDynamics(true_params)
    m_true = mass_matrix_diagonal(true_params)
    eta, phi = np.array(ETA), np.array(PHI)
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(200):
        case = random_case(rng)
        s, s_dot = sliding_rate(controller, truth, *case)
        outside = np.abs(s) > phi
        power = (s * m_true * s_dot)[outside]
        assert np.all(power <= -0.999 * (eta * np.abs(s))[outside] + 1e-9), (hydro_scale, power)
        assert power.sum() < -0.5 * (eta * np.abs(s))[outside].sum()
        checked += int(outside.sum())
    assert checked > 0.8 * 200 * 6


def test_sliding_condition_fails_beyond_the_uncertainty_bound() -> None:
    """The bound matters: with the controller told the model is exact
    (uncertainty_bound = 0) and true hydrodynamics 4x nominal, K = eta alone no
    longer dominates the model error, and eq 33 is violated somewhere."""
    controller = SlidingModeController(UNLIMITED, default_gains(uncertainty_bound=0.0))
    true_params = UNLIMITED.scaled(4.0)
    truth = VehicleDynamics(true_params)
    m_true = mass_matrix_diagonal(true_params)
    eta, phi = np.array(ETA), np.array(PHI)
    rng = np.random.default_rng(13)
    violated = False
    for _ in range(100):
        s, s_dot = sliding_rate(controller, truth, *random_case(rng))
        outside = np.abs(s) > phi
        violated |= bool(np.any((s * m_true * s_dot)[outside] > -(eta * np.abs(s))[outside]))
    assert violated


def test_sliding_surface_is_zero_on_the_reference() -> None:
    """On the reference trajectory (pose, velocity match) s = 0 (eq 19), and the
    control is then the pure feed-forward tau^ (eq 20): here, at rest with the
    reference at rest, no force at all."""
    controller = SlidingModeController(UNLIMITED, default_gains())
    state = np.zeros(12)
    state[6:] = [1.0, -2.0, 4.0, 0.1, -0.2, 1.3]
    forces, s = controller.compute(state, state[6:].copy(), np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(s, 0.0, atol=1e-15)
    np.testing.assert_allclose(forces, 0.0, atol=1e-12)


def test_sliding_surface_for_a_level_vehicle() -> None:
    """Level and heading north (J = I), s = (nu - eta_d_dot) + Lambda (eta - eta_d), by hand
    (the printed eq 19: no limit on the approach speed)."""
    controller = SlidingModeController(UNLIMITED, default_gains(approach_speed=0.0, approach_rate=0.0))
    state = np.zeros(12)
    state[:6] = [0.3, -0.1, 0.2, 0.0, 0.0, 0.0]
    state[6:9] = [1.0, 2.0, 3.0]
    pose_d = np.array([0.0, 2.5, 4.0, 0.0, 0.0, 0.2])
    rate_d = np.array([0.1, 0.0, 0.0, 0.0, 0.0, 0.05])
    _, s = controller.compute(state, pose_d, rate_d, np.zeros(6))
    expected = (state[:6] - rate_d) + np.array(LAMBDA) * (state[6:] - pose_d)
    np.testing.assert_allclose(s, expected, atol=1e-14)


def test_the_approach_speed_limit_keeps_the_direction_and_caps_the_speed() -> None:
    """s = q~ + lim(Lambda x_b), lim(v) = v / sqrt(1 + |v|^2 / V^2) on the linear
    and on the angular triple: the same direction as Lambda x_b, never longer than V,
    and Lambda x_b itself near the path."""
    speed, rate = 2.0, 0.5
    limited = SlidingModeController(UNLIMITED, default_gains(approach_speed=speed, approach_rate=rate))
    printed = SlidingModeController(UNLIMITED, default_gains(approach_speed=0.0, approach_rate=0.0))
    state = np.zeros(12)
    for error, heading in (([6.0, 0.0, 4.0], 1.5), ([0.01, -0.02, 0.005], 0.001)):
        pose_d = np.array([*error, 0.0, 0.0, heading])
        _, s = limited.compute(state, pose_d, np.zeros(6), np.zeros(6))
        _, v = printed.compute(state, pose_d, np.zeros(6), np.zeros(6))   # at rest: s = Lambda x_b
        for part, cap in ((slice(0, 3), speed), (slice(3, 6), rate)):
            norm = np.linalg.norm(v[part])
            np.testing.assert_allclose(s[part], v[part] / math.sqrt(1.0 + norm ** 2 / cap ** 2), rtol=1e-12)
            assert np.linalg.norm(s[part]) < cap
        if np.linalg.norm(v[:3]) < 0.1:
            np.testing.assert_allclose(s, v, rtol=2e-3)


# ----------------------------------------------------------------- switching, eq 22
def test_saturation_function() -> None:
    """sat(a) = a for |a| < 1, sgn(a) otherwise (eq 22)."""
    a = np.array([-5.0, -1.0, -0.3, 0.0, 0.7, 1.0, 2.5])
    np.testing.assert_array_equal(saturation(a), [-1.0, -1.0, -0.3, 0.0, 0.7, 1.0, 1.0])


def test_switching_with_zero_layer_is_sign() -> None:
    """phi = 0 is the pure sliding mode: exactly sgn(s), including sgn(0) = 0 and
    arbitrarily small |s| (no division by zero)."""
    s = np.array([1e-300, -1e-300, 0.0, 3.0, -2.0, 1e-12])
    np.testing.assert_array_equal(switching(s, np.zeros(6)), [1.0, -1.0, 0.0, 1.0, -1.0, 1.0])


def test_switching_inside_and_outside_the_layer() -> None:
    """With phi > 0: s / phi inside the layer, sgn(s) outside; components with
    phi = 0 in the same vector still switch as sgn."""
    phi = np.array([0.1, 0.1, 0.5, 0.0, 2.0, 0.1])
    s = np.array([0.05, -0.2, -0.25, -0.01, 1.0, 0.1])
    np.testing.assert_allclose(switching(s, phi), [0.5, -1.0, -0.5, -1.0, 0.5, 1.0], rtol=1e-15)


def controller_switching(phi: np.ndarray, state: np.ndarray, pose_d: np.ndarray,
                         rate_d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The switching term the controller actually applies, recovered from its output:
    tau depends on eta only through -(F + eta) sat(s / phi), so the difference of
    two controllers that differ only in eta is -(eta_2 - eta_1) sat(s / phi)."""
    zero = np.zeros(6)
    one = SlidingModeController(UNLIMITED, default_gains(phi=phi, eta=np.full(6, 1.0)))
    two = SlidingModeController(UNLIMITED, default_gains(phi=phi, eta=np.full(6, 3.0)))
    f1, s = one.compute(state, pose_d, rate_d, zero)
    f2, _ = two.compute(state, pose_d, rate_d, zero)
    b = vehicle.allocation_matrix(UNLIMITED)
    return -(b @ (f2 - f1)) / 2.0, s


def test_controller_applies_sign_when_phi_is_zero() -> None:
    """In the controller, phi = 0 gives a full +-K step for any nonzero s, however small."""
    state = np.zeros(12)
    state[:6] = [1e-7, -1e-7, 2e-7, -3e-7, 1e-7, -1e-7]     # tiny velocity errors
    applied, s = controller_switching(np.zeros(6), state, np.zeros(6), np.zeros(6))
    assert np.all(np.abs(s) > 0)
    np.testing.assert_allclose(applied, np.sign(s), atol=1e-9)


def test_controller_applies_saturation_inside_the_layer() -> None:
    """Inside the boundary layer the controller's switching term is s / phi (no chattering)."""
    state = np.zeros(12)
    state[:6] = [0.02, -0.03, 0.01, 0.04, -0.02, 0.05]
    phi = np.full(6, 0.1)
    applied, s = controller_switching(phi, state, np.zeros(6), np.zeros(6))
    assert np.all(np.abs(s) < phi)
    np.testing.assert_allclose(applied, s / phi, atol=1e-9)


def test_the_outputs_from_the_contracts_inputs_are_compute_to_the_bit() -> None:
    """outputs(), the FMU's and the HIL board's call, takes the 30 inputs in the contract's
    order [pose_d, rate_d, acceleration_d, state] and returns compute()'s [f, s]."""
    from subjugator.fmus.controller.pd_law import PDController, PDGains, KD, KP
    rng = np.random.default_rng(9)
    laws = (SlidingModeController(vehicle.NOMINAL, default_gains()),
            PDController(PDGains(np.array(KP), np.array(KD))))
    for _ in range(50):
        inputs = rng.normal(0.0, 1.0, 30)
        inputs[28] = rng.uniform(-1.4, 1.4)                  # pitch away from +-90 deg
        for law in laws:
            forces, s = law.compute(inputs[18:], inputs[:6], inputs[6:12], inputs[12:18])
            found = law.outputs(inputs.tolist())
            assert all(type(v) is float for v in found)
            assert found == forces.tolist() + s.tolist()

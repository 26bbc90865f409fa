"""The vehicle model of eqs 8-15: thruster map B, saturation, terminal speeds
under quadratic drag, the paper's constants, hydrodynamic scaling and the
water current.

Terminal speeds are checked against the closed form of M nu_dot = F - d |nu| nu
(steady state nu = sqrt(F / d)), and the current against the exact solution
of the decoupled relative-velocity equation.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from subjugator.fmus.common import vehicle
from subjugator.fmus.common.kinematics import rotation_body_to_ned
from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics, allocation_matrix, mass_matrix_diagonal, saturate
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant
from helpers import rk4_step

INCH = 0.0254
LB = 0.45359237
W = 29.1 * INCH          # paper IV.A, width
L = 53.37 * INCH         # paper IV.A, length


def simulate(dynamics: VehicleDynamics, tau: np.ndarray, duration: float, dt: float = 0.01,
             state: np.ndarray | None = None) -> np.ndarray:
    """RK4 with constant tau, as the plant does."""
    x = np.zeros(12) if state is None else np.asarray(state, float).copy()
    for _ in range(int(round(duration / dt))):
        x = rk4_step(lambda s: dynamics.derivative(s, tau), x, dt)
    return x


# -------------------------------------------------------------------------- B, eq 14
def allocation_from_geometry(width: float, length: float) -> np.ndarray:
    """B rebuilt from motor positions and directions, tau = [sum f d ; sum r x f d].

    Body frame x forward, y starboard, z down.  Surge motors sit at y = -+w/2
    (left, right) and push along +x; sway motors at z = -+w/2 (top, bottom; the
    paper uses w/2 as their lever arm) push along +y; heave motors at
    x = +-L/2 (front, back) push along -z (up) for positive force.
    """
    motors = [((0.0, -width / 2, 0.0), (1.0, 0.0, 0.0)),    # f_xL
              ((0.0, width / 2, 0.0), (1.0, 0.0, 0.0)),     # f_xR
              ((0.0, 0.0, -width / 2), (0.0, 1.0, 0.0)),    # f_yT
              ((0.0, 0.0, width / 2), (0.0, 1.0, 0.0)),     # f_yB
              ((length / 2, 0.0, 0.0), (0.0, 0.0, -1.0)),   # f_zF
              ((-length / 2, 0.0, 0.0), (0.0, 0.0, -1.0))]  # f_zB
    columns = [np.concatenate((d, np.cross(r, d))) for r, d in motors]
    return np.column_stack(columns)


def test_allocation_hand_computed_cases() -> None:
    """Single motors and pairs give the forces and torques worked out by hand."""
    b = allocation_matrix(NOMINAL)
    f = np.zeros(6)
    f[0] = 10.0                                          # left surge motor only
    np.testing.assert_allclose(b @ f, [10, 0, 0, 0, 0, W / 2 * 10], atol=1e-12)
    f = np.array([0, 10.0, 0, 0, 0, 0])                  # right surge: yaws to port
    np.testing.assert_allclose(b @ f, [10, 0, 0, 0, 0, -W / 2 * 10], atol=1e-12)
    f = np.array([5.0, 5.0, 0, 0, 0, 0])                 # both surge: pure surge
    np.testing.assert_allclose(b @ f, [10, 0, 0, 0, 0, 0], atol=1e-12)
    f = np.array([0, 0, 3.0, -3.0, 0, 0])                # sway couple: pure roll
    np.testing.assert_allclose(b @ f, [0, 0, 0, W * 3, 0, 0], atol=1e-12)
    f = np.array([0, 0, 0, 0, 7.0, 7.0])                 # both heave up: Fz = -14 (NED z down)
    np.testing.assert_allclose(b @ f, [0, 0, -14, 0, 0, 0], atol=1e-12)
    f = np.array([0, 0, 0, 0, 7.0, 0])                   # front up: bow rises, Ty = +L/2 * 7
    np.testing.assert_allclose(b @ f, [0, 0, -7, 0, L / 2 * 7, 0], atol=1e-12)


def test_allocation_matches_lever_arm_geometry() -> None:
    """Eq 14 is exactly the r x f of the motor layout (signs follow the NED body frame)."""
    np.testing.assert_allclose(allocation_matrix(NOMINAL), allocation_from_geometry(W, L),
                               atol=1e-12)


def test_allocation_inverse() -> None:
    """B is regular, and VehicleDynamics' B^-1 inverts it: tau -> f -> tau round-trips."""
    dyn = VehicleDynamics(NOMINAL)
    np.testing.assert_allclose(dyn.allocation_inverse @ dyn.allocation, np.eye(6), atol=1e-12)
    rng = np.random.default_rng(1)
    for _ in range(20):
        tau = rng.normal(scale=50.0, size=6)
        np.testing.assert_allclose(dyn.thrust_to_tau(dyn.tau_to_thrust(tau)), tau, atol=1e-10)


def test_saturation_clips_only_large_forces() -> None:
    """Each motor is limited to +-107 N (IV.B); smaller commands pass unchanged."""
    forces = np.array([150.0, -200.0, 107.0, -107.0, 50.5, -0.25])
    out = saturate(forces, NOMINAL.thrust_max)
    np.testing.assert_array_equal(out, [107.0, -107.0, 107.0, -107.0, 50.5, -0.25])
    small = np.linspace(-106.9, 106.9, 13)
    np.testing.assert_array_equal(saturate(small, 107.0), small)


def test_plant_applies_saturation() -> None:
    """The plant FMU reports, and applies, forces clipped to thrust_max."""
    plant = SubjugatorPlant(instance_name="plant")
    plant.exit_initialization_mode()
    plant.motor_input.set([500.0, -500.0, 20.0, 0.0, 0.0, -300.0])
    assert plant.do_step(0.0, 0.01)
    np.testing.assert_array_equal(plant.applied_output.get(), [107, -107, 20, 0, 0, -107])


# ------------------------------------------------------------------ terminal speeds
@pytest.mark.parametrize("axis, forces", [
    (0, [50.0, 50.0, 0, 0, 0, 0]),          # surge: F = 100 N, no yaw torque
    (1, [0, 0, 50.0, 50.0, 0, 0]),          # sway: F = 100 N, no roll torque
])
def test_terminal_linear_speed(axis: int, forces: list[float]) -> None:
    """Constant thrust F balances quadratic drag at nu = sqrt(F / d) (eq 8, steady state)."""
    dyn = VehicleDynamics(NOMINAL)
    tau = dyn.thrust_to_tau(np.array(forces))
    x = simulate(dyn, tau, 60.0)
    expected = math.sqrt(100.0 / NOMINAL.drag[axis])
    assert x[axis] == pytest.approx(expected, rel=1e-3)
    others = np.delete(x[:6], axis)
    np.testing.assert_allclose(others, 0.0, atol=1e-12)   # diagonal model: no cross-coupling


def test_terminal_yaw_rate() -> None:
    """A constant yaw couple Tz = w F spins up to r = sqrt(Tz / d_r), and the
    heading grows at that rate (T = I when level)."""
    dyn = VehicleDynamics(NOMINAL)
    f = 30.0
    tau = dyn.thrust_to_tau(np.array([f, -f, 0, 0, 0, 0]))
    assert tau[5] == pytest.approx(W * f)
    x = simulate(dyn, tau, 60.0)
    expected = math.sqrt(W * f / NOMINAL.drag[5])
    assert x[5] == pytest.approx(expected, rel=1e-3)
    np.testing.assert_allclose(x[:5], 0.0, atol=1e-12)
    np.testing.assert_allclose(x[6:11], 0.0, atol=1e-12)   # spins in place


def test_terminal_speed_through_plant_fmu() -> None:
    """The plant FMU (sub-stepped RK4 of the same model) reaches sqrt(F / d_u) too,
    and its position then grows at that speed."""
    plant = SubjugatorPlant(instance_name="plant")
    plant.exit_initialization_mode()
    plant.motor_input.set([50.0, 50.0, 0, 0, 0, 0])
    for k in range(600):
        assert plant.do_step(0.1 * k, 0.1)
    state = plant.state_output.get()
    expected = math.sqrt(100.0 / NOMINAL.drag[0])
    assert state[0] == pytest.approx(expected, rel=1e-3)
    x1 = state[6]
    assert plant.do_step(60.0, 1.0)
    assert plant.state_output.get()[6] - x1 == pytest.approx(expected, rel=1e-3)


def test_speed_follows_tanh_spin_up() -> None:
    """From rest, M u_dot = F - d u^2 has u(t) = u_inf tanh(t sqrt(F d) / M); RK4 at
    10 ms must follow it (a check of the mass, not only the drag)."""
    dyn = VehicleDynamics(NOMINAL)
    big_f = 100.0
    m_u = NOMINAL.mass + NOMINAL.added_mass[0]
    d_u = NOMINAL.drag[0]
    t = 0.5
    x = simulate(dyn, dyn.thrust_to_tau(np.array([50.0, 50.0, 0, 0, 0, 0])), t)
    expected = math.sqrt(big_f / d_u) * math.tanh(t * math.sqrt(big_f * d_u) / m_u)
    assert x[0] == pytest.approx(expected, rel=1e-6)


# ------------------------------------------------------------------------ constants
def test_nominal_constants_match_paper() -> None:
    """IV.A: 150 lb, 53.37 x 29.1 x 27.45 in, radii of gyration 24.6402, 9.7861,
    23.9856 in (x and y exchanged in the physical vehicle, kept as printed in
    PAPER_PRINTED); IV.B: 107 N per motor.  Values converted here by hand."""
    assert NOMINAL.mass == pytest.approx(68.0389, abs=1e-4)           # 150 lb
    assert NOMINAL.mass == pytest.approx(150 * LB, rel=1e-12)
    assert NOMINAL.length == pytest.approx(1.355598, rel=1e-9)         # 53.37 in
    assert NOMINAL.width == pytest.approx(0.73914, rel=1e-9)           # 29.1 in
    assert vehicle.HEIGHT == pytest.approx(0.69723, rel=1e-9)          # 27.45 in
    k = np.array([24.6402, 9.7861, 23.9856]) * INCH
    np.testing.assert_allclose(vehicle.PAPER_PRINTED.inertia, 150 * LB * k ** 2, rtol=1e-12)
    np.testing.assert_allclose(NOMINAL.inertia, 150 * LB * k[[1, 0, 2]] ** 2, rtol=1e-12)
    assert NOMINAL.inertia[1] == pytest.approx(26.6, abs=0.1)          # 68.04 * 0.6259^2
    assert NOMINAL.inertia[0] == pytest.approx(4.20, abs=0.01)         # 68.04 * 0.2486^2
    assert NOMINAL.thrust_max == 107.0
    assert 107.0 / 4.4482216 == pytest.approx(24.05, abs=0.01)         # "24 lbf"


def test_nominal_parameters_are_positive_and_finite() -> None:
    """Every mass, inertia, added mass and drag coefficient must be > 0 (the
    mass matrix must be positive definite and drag dissipative)."""
    p = NOMINAL
    values = [p.mass, *p.inertia, *p.added_mass, *p.drag, p.length, p.width, p.thrust_max]
    assert all(math.isfinite(v) and v > 0.0 for v in values)
    assert np.all(mass_matrix_diagonal(p) > np.array([p.mass] * 3 + list(p.inertia)))


def test_nominal_linear_drag_is_half_rho_cd_area() -> None:
    """d = C_d rho A / 2 (eq 8) with the documented C_d and the projected areas."""
    rho = 1000.0
    h = 27.45 * INCH
    expected = [0.5 * rho * 0.8 * W * h, 0.5 * rho * 1.0 * L * h, 0.5 * rho * 1.0 * L * W]
    np.testing.assert_allclose(NOMINAL.drag[:3], expected, rtol=1e-12)


def test_added_mass_matches_lambs_table() -> None:
    """Lamb's tabulated k-factors of a prolate spheroid (Lamb, Hydrodynamics, 1932,
    sec. 373; reproduced in most marine-hydrodynamics texts): a/b = 1.5 gives
    k1 = 0.305, k2 = 0.621, k' = 0.094; a/b = 2 gives 0.209, 0.702, 0.240.  Subjugator's a/b = L / sqrt(W H) = 1.89 lies in
    between, so its factors must be bracketed by those two rows."""
    aspect = L / math.sqrt(W * 27.45 * INCH)
    assert 1.5 < aspect < 2.0
    k = np.asarray(NOMINAL.added_mass[:3]) / NOMINAL.mass
    assert 0.209 < k[0] < 0.305
    assert 0.621 < k[1] < 0.702
    assert k[1] == pytest.approx(k[2])
    k_rot = np.asarray(NOMINAL.added_mass[3:]) / np.asarray(NOMINAL.inertia)
    assert np.all((0.094 < k_rot) & (k_rot < 0.240))


def test_scaled_changes_hydrodynamics_only() -> None:
    """scaled(k) multiplies added mass and drag by k and leaves the rigid body,
    geometry and thrust limit alone (the paper's Figures 8-9 scaling)."""
    for k in (0.0, 0.5, 4.0):
        s = NOMINAL.scaled(k)
        np.testing.assert_allclose(s.added_mass, k * np.asarray(NOMINAL.added_mass), rtol=1e-15)
        np.testing.assert_allclose(s.drag, k * np.asarray(NOMINAL.drag), rtol=1e-15)
        for field in ("mass", "inertia", "length", "width", "thrust_max"):
            assert getattr(s, field) == getattr(NOMINAL, field)
    assert NOMINAL.scaled(1.0) == NOMINAL
    assert dataclasses.replace(NOMINAL) == NOMINAL      # frozen value type


def test_scaled_drag_changes_terminal_speed_by_sqrt() -> None:
    """Four times the drag halves the terminal speed (sqrt law)."""
    base = simulate(VehicleDynamics(NOMINAL), np.array([100.0, 0, 0, 0, 0, 0]), 30.0)[0]
    heavy = simulate(VehicleDynamics(NOMINAL.scaled(4.0)), np.array([100.0, 0, 0, 0, 0, 0]), 30.0)[0]
    assert heavy == pytest.approx(base / 2.0, rel=1e-4)


# -------------------------------------------------------------------------- current
def test_vehicle_drifts_with_the_current() -> None:
    """With zero thrust in a constant current the relative velocity decays as the
    exact solution of M v_r' = -d |v_r| v_r, v_r(0) = -c:
        v_r(t) = v_r(0) / (1 + d |v_r(0)| t / M),
    so the vehicle tends to the current's velocity (level attitude: body = NED axes)."""
    current = np.array([0.3, -0.2, 0.1])
    dyn = VehicleDynamics(NOMINAL, current_ned=current)
    t = 60.0
    x = simulate(dyn, np.zeros(6), t)
    m = mass_matrix_diagonal(NOMINAL)[:3]
    d = np.asarray(NOMINAL.drag[:3])
    v_r0 = -current
    expected_relative = v_r0 / (1.0 + d * np.abs(v_r0) * t / m)
    np.testing.assert_allclose(x[:3] - current, expected_relative, rtol=1e-4, atol=1e-9)
    # Whatever the current, quadratic drag bounds the lag by M / (d t): small after 60 s.
    assert np.all(np.abs(x[:3] - current) < m / (d * t))
    assert np.all(np.abs(x[:3] - current) < 0.01)
    # Position: integral of c + v_r, i.e. c t + sign(v_r0) (M / d) ln(1 + d |v_r0| t / M).
    expected_position = current * t + np.sign(v_r0) * m / d * np.log1p(d * np.abs(v_r0) * t / m)
    np.testing.assert_allclose(x[6:9], expected_position, rtol=1e-4)
    np.testing.assert_allclose(x[3:6], 0.0, atol=1e-12)
    np.testing.assert_allclose(x[9:12], 0.0, atol=1e-12)


def test_current_seen_in_a_turned_body() -> None:
    """Heading east (psi = 90 deg) a northward current appears as sway to port
    (-v); the vehicle, at rest in the water, must end with body velocity R' c."""
    current = np.array([0.25, 0.0, 0.0])
    dyn = VehicleDynamics(NOMINAL, current_ned=current)
    start = np.zeros(12)
    start[11] = math.pi / 2
    x = simulate(dyn, np.zeros(6), 200.0, dt=0.05, state=start)
    np.testing.assert_allclose(x[:3], [0.0, -0.25, 0.0], atol=3e-3)
    assert x[11] == pytest.approx(math.pi / 2, abs=1e-12)


def test_current_with_matched_velocity_is_equilibrium() -> None:
    """A vehicle moving with the water feels no drag and no force: nothing changes."""
    current = np.array([0.2, 0.1, -0.05])
    dyn = VehicleDynamics(NOMINAL, current_ned=current)
    state = np.zeros(12)
    state[:3] = current
    np.testing.assert_allclose(dyn.body_acceleration(state, np.zeros(6)), 0.0, atol=1e-15)


def test_current_added_mass_term_while_turning() -> None:
    """Eq 7 puts the added mass on the relative acceleration: M_a (nu_dot - d/dt R'c).
    For a body that moves with the water (no drag) while yawing, the linear
    acceleration must therefore be M_a (d/dt R'c) / M; d/dt R'c is taken here
    by a central difference of R'(psi(t)) c, not from the code's formula."""
    current = np.array([0.2, 0.1, 0.0])
    dyn = VehicleDynamics(NOMINAL, current_ned=current)
    psi, r = 0.4, 0.5

    def rotation(angle: float) -> np.ndarray:
        return rotation_body_to_ned(0.0, 0.0, angle)

    state = np.zeros(12)
    state[11] = psi
    state[:3] = rotation(psi).T @ current
    state[5] = r
    h = 1e-6
    current_rate = (rotation(psi + r * h).T @ current - rotation(psi - r * h).T @ current) / (2 * h)
    m = mass_matrix_diagonal(NOMINAL)
    acc = dyn.body_acceleration(state, np.zeros(6))
    np.testing.assert_allclose(acc[:3], np.asarray(NOMINAL.added_mass[:3]) * current_rate / m[:3],
                               rtol=1e-8, atol=1e-12)
    # The yaw rate decays by its own quadratic drag only.
    assert acc[5] == pytest.approx(-NOMINAL.drag[5] * r * r / m[5], rel=1e-12)

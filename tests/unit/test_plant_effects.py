"""The plant's effects (fmus/common/plant_effects.py): off, the paper's plant to the bit; on,
each does what it says, checked against closed-form expectations."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from subjugator.fmus.common.draw_blocks import BLOCK_ROWS
from subjugator.fmus.common.kinematics import rigid_body_kernel
from subjugator.fmus.common.measurement import MEASURED_INDEX, NOISE_STD, MEASURED_STATES
from subjugator.fmus.common import plant_effects
from subjugator.fmus.common.plant_effects import GRAVITY, gauss_markov_step
from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics, mass_matrix_diagonal, saturate
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant

from subjugator.engine.inprocess import ModelUnit

H = 0.01


def plant(**parameters) -> SubjugatorPlant:
    """An initialised plant slave with these parameters (Real or Integer, by name)."""
    unit = ModelUnit("plant", SubjugatorPlant)      # the in-process engine's own set-up path
    unit.instantiate()
    for name, value in parameters.items():
        unit.set_value(name, value)
    unit.initialize(0.0, None)
    return unit.slave


def refused(**parameters) -> str:
    slave = SubjugatorPlant(instance_name="plant")
    by_name = {v.name: v for v in slave.vars.values()}
    for name, value in parameters.items():
        variable = by_name[name]
        setter = slave.set_integer if type(variable).__name__ == "Integer" else slave.set_real
        setter([variable.value_reference], [value])
    with pytest.raises(Exception):
        slave.exit_initialization_mode()
    return slave.log_queue[-1].msg


def read(slave: SubjugatorPlant, *names: str) -> np.ndarray:
    refs = {v.name: v for v in slave.vars.values()}
    out = []
    for n in names:
        v = refs[n]
        out.append(slave.get_integer([v.value_reference])[0] if type(v).__name__ == "Integer"
                   else slave.get_real([v.value_reference])[0])
    return np.array(out, dtype=float)


def run(slave: SubjugatorPlant, forces, steps: int, record=()) -> np.ndarray:
    """Step with constant (or per-step) forces; the recorded outputs after each step."""
    forces = np.asarray(forces, dtype=float)
    rows = []
    for k in range(steps):
        slave.motor_input.set(forces if forces.ndim == 1 else forces[k])
        assert slave.do_step(k * H, H), [m.msg for m in slave.log_queue]
        if record:
            rows.append(read(slave, *record))
    return np.array(rows)


# --------------------------------------------------------------- defaults: the paper's plant
@pytest.mark.parametrize("scale, seed, current", [(1.0, 0, (0.0, 0.0, 0.0)), (4.0, 3, (0.1, -0.05, 0.0))])
def test_defaults_are_the_papers_plant_to_the_bit(scale, seed, current) -> None:
    """The paper's plant written out (eq 12 tau = B f of the saturated forces, the kernel RK4,
    PCG64(seed) with eight draws per publish, angles wrapped) against the FMU with defaults."""
    slave = plant(hydro_scale=scale, seed=seed, current_north=current[0], current_east=current[1])
    dynamics = VehicleDynamics(NOMINAL.scaled(scale), current_ned=np.array(current))
    rng = np.random.Generator(np.random.PCG64(seed))
    noise = np.array([NOISE_STD[n] for n in MEASURED_STATES])

    def measure(state):
        m = state[MEASURED_INDEX] + noise * rng.standard_normal(8)
        for i in (5, 6, 7):
            m[i] = rigid_body_kernel.wrap_angle(float(m[i]))
        return m

    state = np.zeros(12)
    assert np.array_equal(slave.measurement_output.get(), measure(state))
    forces = np.clip(60.0 * np.random.default_rng(11).standard_normal((1500, 6)), -130, 130)
    for k in range(1500):
        slave.motor_input.set(forces[k])
        assert slave.do_step(k * H, H)
        applied = saturate(forces[k], NOMINAL.thrust_max)
        state = dynamics.rk4(state, dynamics.thrust_to_tau(applied), H, 1)
        state[9] = rigid_body_kernel.wrap_angle(float(state[9]))
        state[11] = rigid_body_kernel.wrap_angle(float(state[11]))
        measured = measure(state)
        assert np.array_equal(slave.state_output.get(), state), k
        assert np.array_equal(slave.measurement_output.get(), measured), k
    assert read(slave, "dvl_valid", "count_heave", "count_gyro", "count_depth", "count_tilt",
                "count_compass", "count_dvl").tolist() == [0, 1500, 1500, 1500, 1500, 1500, 0]
    assert np.array_equal(slave.thrust_output.get(), saturate(forces[-1], NOMINAL.thrust_max))
    assert slave.current_output.get().tolist() == list(current)


def test_the_one_call_step_is_the_general_step_to_the_bit() -> None:
    """With every effect off the plant steps through paper_plant_kernel.paper_step, one call;
    the effects' step (plant_effects_kernel.effects_step, every effect's branch off, then
    the sampling logic) gives the same outputs bit for bit, and an effect switched on
    leaves the paper's step."""
    fast, general = plant(seed=4, hydro_scale=2.0), plant(seed=4, hydro_scale=2.0)
    assert fast.paper_only
    general.paper_only = False
    forces = np.clip(80.0 * np.random.default_rng(2).standard_normal((800, 6)), -130, 130)
    names = [v.name for v in fast.vars.values() if v.causality.name == "output"]
    for k in range(800):
        for slave in (fast, general):
            slave.motor_input.set(forces[k])
            assert slave.do_step(k * H, H)
        assert np.array_equal(read(fast, *names), read(general, *names)), k
    assert not plant(gyro_bias_std=0.01).paper_only
    assert not plant(period_depth=0.1).paper_only


# ------------------------------------------------------------------------------ thrusters
def test_thruster_lag_is_a_first_order_step_response() -> None:
    slave = plant(thruster_time_constant=0.1)
    thrust = run(slave, [50.0, 0, 0, 0, 0, 0], 60, record=("thrust_f_xL",))[:, 0]
    k = np.arange(1, 61)
    np.testing.assert_allclose(thrust, 50.0 * (1.0 - np.exp(-H * k / 0.1)), rtol=0, atol=5e-5)
    x = H / 0.1        # RK4's own step factor for f_dot = -f/T: the Taylor series of e^-x to x^4
    rk4 = 1 - x + x ** 2 / 2 - x ** 3 / 6 + x ** 4 / 24
    np.testing.assert_allclose(thrust, 50.0 * (1.0 - rk4 ** k), rtol=1e-12)


def test_deadband_and_reverse_ratio() -> None:
    slave = plant(thruster_deadband=0.5, reverse_thrust_ratio=0.8)
    run(slave, [0.4, -0.4, 0.6, -50.0, 50.0, -200.0], 1)
    assert slave.thrust_output.get().tolist() == [0.0, 0.0, 0.6, -40.0, 50.0, -0.8 * 107.0]
    still = plant(thruster_deadband=0.5)
    run(still, [0.4, 0.4, 0.0, 0.0, 0.0, 0.0], 100)
    assert still.state_output.get()[0] == 0.0            # inside the dead zone nothing moves


# ------------------------------------------------------------------------------ current
def test_gauss_markov_has_its_stationary_sigma_and_correlation() -> None:
    rng = np.random.default_rng(5)
    std, tc, n = 0.05, 1.0, 200_000
    c = np.empty(n)
    value = np.array([std * rng.standard_normal()])
    for k in range(n):
        value = gauss_markov_step(value, std, tc, H, rng.standard_normal(1))
        c[k] = value[0]
    assert abs(c.std() / std - 1.0) < 0.05
    lag = int(tc / H)
    correlation = np.corrcoef(c[:-lag], c[lag:])[0, 1]
    assert abs(correlation - math.exp(-1.0)) < 0.06


def test_the_gauss_markov_current_is_output_and_moves_the_vehicle() -> None:
    slave = plant(current_north=0.1, current_gm_std=0.05, current_gm_time=100.0, seed=2)
    current = run(slave, np.zeros(6), 300, record=("current_true_north", "current_true_east",
                                                    "current_true_down"))
    assert np.ptp(current[:, 0]) > 0 and np.ptp(current[:, 1]) > 0 and np.all(current[:, 2] == 0.0)
    assert abs(current[0, 0] - 0.1) < 0.25 and np.all(np.abs(np.diff(current[:, 1])) < 0.01)


def test_a_drifting_vehicle_takes_the_waters_velocity() -> None:
    """Drag acts on the relative velocity (eq 7): with no thrust the vehicle goes with the water."""
    slave = plant(current_north=0.2)
    run(slave, np.zeros(6), 6000)
    u = slave.state_output.get()[0]
    assert 0.19 < u <= 0.2


# ---------------------------------------------------------------- structural hydrodynamics
def test_buoyancy_gives_the_net_vertical_force() -> None:
    slave = plant(buoyancy_ratio=1.01)
    run(slave, np.zeros(6), 1)
    expected = -0.01 * NOMINAL.mass * GRAVITY / mass_matrix_diagonal(NOMINAL)[2] * H   # rises (z down)
    assert slave.state_output.get()[2] == pytest.approx(expected, rel=1e-4)


def test_linear_damping_decays_exponentially() -> None:
    d = 40.0
    slave = plant(linear_damping_u=d, drag_scale_u=1e-12, initial_u=0.5)
    u = run(slave, np.zeros(6), 200, record=("u",))[:, 0]
    t = H * np.arange(1, 201)
    np.testing.assert_allclose(u, 0.5 * np.exp(-d * t / mass_matrix_diagonal(NOMINAL)[0]), rtol=1e-8)


def test_coriolis_forces_do_no_work() -> None:
    """nu' C(nu) nu = 0 (Fossen 2011 eq 3.46 is skew-symmetric): with no drag and no thrust the
    kinetic energy 1/2 nu' M nu stays, while the motion turns."""
    tiny = {f"drag_scale_{d}": 1e-12 for d in "uvwpqr"}
    slave = plant(coriolis=1, initial_u=0.5, initial_v=-0.2, initial_r=0.3, **tiny)
    m = mass_matrix_diagonal(NOMINAL)
    nu0 = slave.state_output.get()[:6]
    run(slave, np.zeros(6), 1000)
    nu = slave.state_output.get()[:6]
    assert np.max(np.abs(nu - nu0)) > 0.05                       # the terms act
    assert 0.5 * nu @ (m * nu) == pytest.approx(0.5 * nu0 @ (m * nu0), rel=1e-7)


def test_a_low_centre_of_gravity_rights_the_vehicle() -> None:
    """CG below CB (z_g > 0): g(eta) of Fossen 2011 eq 4.6 gives the restoring moment
    -z_g W sin(phi); the first step's roll acceleration matches M^-1 of eq 3.44 applied to it."""
    zg, phi = 0.02, 0.2
    slave = plant(cg_z=zg, initial_roll=phi)
    run(slave, np.zeros(6), 1)
    m = np.diag(mass_matrix_diagonal(NOMINAL))
    m[0, 4], m[1, 3] = NOMINAL.mass * zg, -NOMINAL.mass * zg         # m S(r_g) blocks of eq 3.44
    m[4, 0], m[3, 1] = NOMINAL.mass * zg, -NOMINAL.mass * zg
    force = np.zeros(6)
    force[3] = -zg * NOMINAL.mass * GRAVITY * math.sin(phi)
    expected = np.linalg.solve(m, force)[3] * H
    assert slave.state_output.get()[3] == pytest.approx(expected, rel=1e-3)
    assert expected < 0


def test_force_noise_has_its_density() -> None:
    s = 0.25
    slave = plant(force_noise_density_u=s, drag_scale_u=1e-12)
    u = run(slave, np.zeros(6), 4000, record=("u",))[:, 0]
    increments = np.diff(np.concatenate(([0.0], u)))
    expected = math.sqrt(s * H) / mass_matrix_diagonal(NOMINAL)[0]
    assert abs(increments.std() / expected - 1.0) < 0.05


# ---------------------------------------------------------------------------------- sensors
def test_sensor_periods_hold_samples_and_count_them() -> None:
    slave = plant(period_depth=0.1, period_compass=0.05)
    rows = run(slave, [0, 0, 0, 0, 30.0, 30.0], 100, record=("z_meas", "count_depth", "count_compass",
                                                             "count_gyro"))
    assert rows[-1, 1:].tolist() == [10, 20, 100]
    new = np.flatnonzero(np.diff(rows[:, 1])) + 1
    assert new.tolist() == list(range(9, 100, 10))             # a new depth sample at each 0.1 s (row k: t = (k+1) h)
    held = np.split(rows[:, 0], new)
    assert all(np.ptp(chunk) == 0.0 for chunk in held)         # held in between


def test_dropouts_lose_samples_at_their_rate() -> None:
    slave = plant(dropout_gyro=0.3)
    run(slave, np.zeros(6), 2000)
    kept = read(slave, "count_gyro", "count_heave")
    assert kept[1] == 2000 and abs(kept[0] - 1400) < 4 * math.sqrt(2000 * 0.21)


def test_gyro_and_compass_biases_add_to_the_measurements() -> None:
    walk = 1e-6
    slave = plant(gyro_bias_std=0.01, compass_bias_std=0.02, gyro_bias_walk_density=walk, seed=4)
    names = ("p_meas", "p", "gyro_bias_true_p", "yaw_meas", "yaw", "compass_bias_true")
    rows = run(slave, np.zeros(6), 3000, record=names)
    error = rows[:, 0] - rows[:, 1] - rows[:, 2]
    assert abs(error.mean()) < 4 * NOISE_STD["p"] / math.sqrt(3000)
    assert abs(error.std() / NOISE_STD["p"] - 1.0) < 0.05
    assert abs(np.mean(rows[:, 3] - rows[:, 4]) - rows[0, 5]) < 4 * NOISE_STD["yaw"] / math.sqrt(3000)
    assert np.all(rows[:, 5] == rows[0, 5])                     # no compass walk asked
    steps = np.diff(rows[:, 2])
    assert abs(steps.std() / math.sqrt(walk * H) - 1.0) < 0.05


def test_the_dvl_pings_at_5_hz_with_its_noise() -> None:
    slave = plant(dvl=1, seed=1)
    rows = run(slave, [20.0, 20.0, 5.0, 5.0, 0, 0], 2000, record=("dvl_u", "u", "dvl_v", "v", "count_dvl",
                                                               "dvl_valid"))
    pings = np.flatnonzero(np.diff(np.concatenate(([0.0], rows[:, 4]))))
    assert pings.tolist() == list(range(19, 2000, 20))            # t = 0.2, 0.4, ... s
    assert rows[-1, 4] == 100 and np.all(rows[:19, 5] == 0) and np.all(rows[19:, 5] == 1)
    error = np.concatenate((rows[pings, 0] - rows[pings, 1], rows[pings, 2] - rows[pings, 3]))
    assert abs(error.std() / 0.01 - 1.0) < 0.15 and abs(error.mean()) < 0.004
    assert all(np.ptp(chunk) == 0.0 for chunk in np.split(rows[:, 0], pings))   # held between pings


def test_dvl_lock_loss_gives_invalid_pings_at_the_markov_chains_rate() -> None:
    rate, outage = 0.2, 1.0
    slave = plant(dvl=1, dvl_lock_loss_rate=rate, dvl_outage_mean=outage)
    valid = run(slave, np.zeros(6), 40_000, record=("dvl_valid", "count_dvl"))
    pings = np.flatnonzero(np.diff(np.concatenate(([0.0], valid[:, 1]))))
    lose, regain = 1 - math.exp(-rate * 0.2), 1 - math.exp(-0.2 / outage)
    unlocked = lose / (lose + regain)
    assert abs(np.mean(valid[pings, 0] == 0) - unlocked) < 0.05
    assert set(np.unique(valid[:, 0])) == {0.0, 1.0}


def test_the_sample_clock_counts_from_the_start_at_most_once_a_step() -> None:
    """plant_effects_kernel.sample_groups: a 25 ms group stepped at 10 ms from t0 = 1 s samples
    at 1.03, 1.05, 1.08, 1.10 s; a group of period 0 every step; a lost sample still moves its
    clock on; the DVL's clock runs only with a DVL."""
    kernel = plant_effects.plant_effects_kernel
    periods = np.array([0.025, 0.0, 0.025, 0.025, 0.025, 0.025])
    index, counts, held = np.ones(6, dtype=np.int64), np.zeros(6, dtype=np.int64), np.zeros(3)
    group_of = np.array([0, 1, 2], dtype=np.int64)
    due, dvl_due = [], []
    for k in range(1, 11):
        uniform = np.array([0.9, 0.9, 0.0, 0.9, 0.9, 0.9])      # group 2: every sample lost
        z = np.full(3, float(k))
        held, integers = kernel.sample_groups(z, round(1.0 + 0.01 * k, 10) - 1.0, periods, index, held, counts,
                                              uniform, np.full(6, 0.5), group_of, int(k <= 5))
        if integers[0] > counts[0]:
            due.append(round(1.0 + 0.01 * k, 10))
            assert held[0] == k
        assert integers[1] == k and held[1] == k and integers[2] == 0 and held[2] == 0.0
        dvl_due.append(int(integers[12]))
        counts, index = integers[:6], integers[6:12]
    assert np.allclose(due, [1.03, 1.05, 1.08, 1.10])
    assert index[2] == index[0] == 5            # the lost group's clock moved as the kept one's
    assert dvl_due == [0, 0, 1, 0, 1, 0, 0, 0, 0, 0] and index[5] == 3   # it stopped after k = 5


# ------------------------------------------------------------------ refusals and FMU state
@pytest.mark.parametrize("parameters, text", [
    ({"dropout_gyro": 1.5}, "parameter dropout_gyro = 1.5 must be <= 1"),
    ({"reverse_thrust_ratio": 0.0}, "parameter reverse_thrust_ratio = 0.0 must be > 0"),
    ({"reverse_thrust_ratio": 1.2}, "parameter reverse_thrust_ratio = 1.2 must be <= 1"),
    ({"coriolis": 2}, "parameter coriolis = 2 must be 0 or 1"),
    ({"dvl": 2}, "parameter dvl = 2 must be 0 or 1"),
    ({"thruster_deadband": 200.0}, "parameter thruster_deadband = 200.0 must be below thrust_max = 107 N"),
    ({"current_gm_time": 0.0}, "parameter current_gm_time = 0.0 must be > 0"),
    ({"dvl_period": -0.2}, "parameter dvl_period = -0.2 must be > 0"),
    ({"linear_damping_q": float("nan")}, "parameter linear_damping_q = nan is not finite"),
    ({"gyro_bias_std": -1.0}, "parameter gyro_bias_std = -1.0 must be >= 0"),
])
def test_bad_effect_parameters_are_refused_by_name(parameters, text) -> None:
    assert text in refused(**parameters)


def test_the_fmu_state_restores_every_effect() -> None:
    """Saved mid-block of the noise streams (draw_blocks.BLOCK_ROWS steps a block) and
    passed through JSON, as pythonfmu serialises it; the steps after it cross a block."""
    options = dict(coriolis=1, thruster_time_constant=0.1, current_gm_std=0.05, dvl=1, dropout_gyro=0.1,
                   period_depth=0.1, gyro_bias_walk_density=1e-8, compass_bias_walk_density=1e-8,
                   force_noise_density_u=0.2, dvl_lock_loss_rate=0.5, seed=9)
    slave = plant(**options)
    saved_at, steps = BLOCK_ROWS + 50, 2 * BLOCK_ROWS + 50
    forces = np.random.default_rng(3).normal(0, 30, (steps, 6))
    run(slave, forces[:saved_at], saved_at)
    saved = json.loads(json.dumps(slave._get_fmu_state()))
    for k in range(saved_at, steps):
        slave.motor_input.set(forces[k])
        slave.do_step(k * H, H)
    first = list(slave._real), list(slave._integer)
    slave._set_fmu_state(saved)
    for k in range(saved_at, steps):
        slave.motor_input.set(forces[k])
        slave.do_step(k * H, H)
    assert (list(slave._real), list(slave._integer)) == first


def test_a_sensor_effect_changes_no_other_draw() -> None:
    """Each effect has its own stream: a DVL, gyro biases and a depth rate leave the true state
    and the other groups' measurements exactly as they were."""
    forces = np.random.default_rng(8).normal(0.0, 30.0, (300, 6))
    names = ("u", "x", "yaw", "w_meas", "roll_meas", "yaw_meas")
    plain = run(plant(seed=5), forces, 300, record=names)
    sensed = run(plant(seed=5, dvl=1, gyro_bias_std=0.01, period_depth=0.1, dropout_dvl=0.1), forces, 300,
                 record=names)
    assert np.array_equal(plain, sensed)

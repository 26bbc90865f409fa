"""The plant's thruster models (fmus/common/thruster_model.py): the default first-order lag
is unchanged; the quadratic propeller with motor dynamics (Yoerger, Cooke and Slotine
1990) gives thrust C_t Omega |Omega|, the steady thrust of its command, and the
closed-form response from rest f_t tanh^2(t / tau), slower at small thrust."""
from __future__ import annotations

import math

import numpy as np
import pytest

from subjugator.fmus.common import thruster_model
from subjugator.fmus.common.thruster_model import (MOTOR_INERTIA, QUADRATIC_PROPELLER, THRUST_COEFFICIENT,
                                        TORQUE_COEFFICIENT, rise_time_constant)
from subjugator.fmus.common.vehicle import THRUST_MAX
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant
from subjugator.engine.inprocess import ModelUnit

H = 0.01


def plant(**parameters) -> SubjugatorPlant:
    unit = ModelUnit("plant", SubjugatorPlant)
    unit.instantiate()
    for name, value in parameters.items():
        unit.set_value(name, value)
    unit.initialize(0.0, None)
    return unit.slave


def thrust_history(slave: SubjugatorPlant, forces, steps: int) -> np.ndarray:
    rows = []
    for k in range(steps):
        slave.motor_input.set(np.asarray(forces, dtype=float))
        assert slave.do_step(k * H, H), [m.msg for m in slave.log_queue]
        rows.append(slave.thrust_output.get())
    return np.array(rows)


def rise_63(thrust: np.ndarray, target: float) -> float:
    """The time (s) at which thrust first reaches 63.2 % of target, interpolated."""
    level = (1.0 - math.exp(-1.0)) * target
    k = int(np.argmax(thrust >= level))
    before = thrust[k - 1] if k else 0.0
    return H * (k + (level - before) / (thrust[k] - before))


def test_the_chosen_constants_follow_from_the_stated_propeller() -> None:
    assert THRUST_COEFFICIENT == pytest.approx(0.4 * 1000 * 0.1 ** 4 / (2 * math.pi) ** 2, rel=1e-15)
    assert thruster_model.FULL_THRUST_SPEED == pytest.approx(325.0, abs=0.5)        # 3100 rpm
    assert rise_time_constant(THRUST_MAX) * thruster_model.RISE_63 == pytest.approx(0.1, rel=1e-12)


def test_the_default_is_the_first_order_lag_unchanged() -> None:
    lag, explicit = plant(thruster_time_constant=0.1), plant(thruster_time_constant=0.1, thruster_model=0)
    forces = [50.0, -20.0, 0, 0, 10.0, 0]
    a, b = thrust_history(lag, forces, 30), thrust_history(explicit, forces, 30)
    assert np.array_equal(a, b)
    x = H / 0.1
    rk4 = 1 - x + x ** 2 / 2 - x ** 3 / 6 + x ** 4 / 24
    np.testing.assert_allclose(a[:, 0], 50.0 * (1.0 - rk4 ** np.arange(1, 31)), rtol=1e-12)


@pytest.mark.parametrize("target", [10.0, 50.0, 107.0])
def test_the_propeller_rises_as_tanh_squared_from_rest(target: float) -> None:
    thrust = thrust_history(plant(thruster_model=QUADRATIC_PROPELLER), [target, 0, 0, 0, 0, 0], 150)[:, 0]
    t = H * np.arange(1, 151)
    expected = target * np.tanh(t / rise_time_constant(target)) ** 2
    np.testing.assert_allclose(thrust, expected, rtol=1e-4, atol=1e-6 * target)


def test_thrust_is_c_t_omega_abs_omega_and_settles_on_the_command_both_ways() -> None:
    slave = plant(thruster_model=QUADRATIC_PROPELLER)
    thrust = thrust_history(slave, [60.0, -30.0, 0, 0, 0, 0], 400)
    np.testing.assert_allclose(thrust[-1, :2], [60.0, -30.0], rtol=1e-9)
    speed = np.array(slave.thruster_state[:2])                      # Omega, rad/s
    np.testing.assert_allclose(THRUST_COEFFICIENT * speed * np.abs(speed), thrust[-1, :2], rtol=1e-15)
    assert speed[0] > 0 > speed[1]
    np.testing.assert_allclose(np.abs(speed), np.sqrt([60.0 / THRUST_COEFFICIENT, 30.0 / THRUST_COEFFICIENT]),
                               rtol=1e-9)


def test_small_commands_respond_slower_as_one_over_the_square_root() -> None:
    """Yoerger et al.'s finding: tau = J / (C_q Omega_t) with Omega_t = sqrt(f_t / C_t)."""
    slave = plant(thruster_model=QUADRATIC_PROPELLER)
    thrust = thrust_history(slave, [10.0, 90.0, 0, 0, 0, 0], 200)
    slow, fast = rise_63(thrust[:, 0], 10.0), rise_63(thrust[:, 1], 90.0)
    assert slow / fast == pytest.approx(3.0, rel=0.02)
    full = rise_63(thrust_history(plant(thruster_model=QUADRATIC_PROPELLER), [THRUST_MAX] + [0] * 5, 50)[:, 0],
                   THRUST_MAX)
    assert full == pytest.approx(0.1, abs=0.002)                    # J's choice: the lag's 0.1 s at full thrust


def test_at_small_thrust_the_propeller_lags_the_first_order_model() -> None:
    propeller = thrust_history(plant(thruster_model=QUADRATIC_PROPELLER), [10.0] + [0] * 5, 10)[-1, 0]
    lag = thrust_history(plant(thruster_time_constant=0.1), [10.0] + [0] * 5, 10)[-1, 0]
    assert propeller < 0.5 * lag                                    # at 0.1 s: 2.4 N against 6.3 N


def test_the_propeller_parameters_change_its_time_response() -> None:
    heavy = plant(thruster_model=QUADRATIC_PROPELLER, motor_inertia=4 * MOTOR_INERTIA)
    thrust = thrust_history(heavy, [50.0] + [0] * 5, 200)[:, 0]
    assert rise_63(thrust, 50.0) == pytest.approx(4 * thruster_model.RISE_63 * rise_time_constant(50.0), rel=0.01)
    assert TORQUE_COEFFICIENT > 0


def test_a_lag_with_the_propeller_model_is_refused_by_name() -> None:
    slave = SubjugatorPlant(instance_name="plant")
    by_name = {v.name: v for v in slave.vars.values()}
    slave.set_integer([by_name["thruster_model"].value_reference], [1])
    slave.set_real([by_name["thruster_time_constant"].value_reference], [0.1])
    with pytest.raises(Exception):
        slave.exit_initialization_mode()
    assert "thruster_time_constant = 0.1 s" in slave.log_queue[-1].msg
    assert "thruster_model = 1" in slave.log_queue[-1].msg

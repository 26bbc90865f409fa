"""The thruster monitor's response test (fmus/estimator/thruster_response.py) on the
rotational rows of the nominal model: healthy motors answer with a gain well above the
thresholds and raise nothing, a dead motor that is asked for a few newtons on average is
isolated, and when both motors of a rate lose their answer at once the test says nothing.

How fast is not judged here: after the fault the gain falls as the least squares forget
the healthy past, about g0 exp(-dt / window_time), to the noise floor that the gyro's noise
and the command's excitation set, and it is declared once it has stayed below its
threshold for ``persistence``.  In these open-loop flights that takes 1-10 s (the sway
pair, with the lowest threshold, the longest); on the closed loop of realistic.ssd, where
the controller asks the dead motor for more, results/thruster_faults measures it."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.thruster_model import DATASHEET_TIME_CONSTANT
from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics, allocation_matrix
from subjugator.fmus.estimator.thruster_monitor import RESPONSE_TEST, MonitorSettings, ThrusterMonitor
from subjugator.fmus.estimator.thruster_response import ResponseSettings, ResponseTest

STEP = 0.01
DYNAMICS = VehicleDynamics(NOMINAL)
B = allocation_matrix(NOMINAL)
INERTIA, ARMS = DYNAMICS.mass_diagonal[3:], B[3:]


def fly(seconds: float, seed: int, dead: int = -1, dead_from: float = np.inf, rates_held: bool = False,
        monitor: ThrusterMonitor | None = None):
    """The rotational rows of eq 9 (M and D diagonal) under commands of a few newtons on
    average with a chattering part (+-4 N, switching every 0.05-0.3 s, as the SMC's),
    through the motors' lag (0.1 s: not the 0.08 s the test assumes); the gyro's white
    noise 0.005 rad/s.  Returns the test (or the monitor) after ``seconds``."""
    rng = np.random.default_rng(seed)
    test = ResponseTest(INERTIA, ARMS) if monitor is None else monitor.response
    delivered, omega, nu = np.zeros(6), np.zeros(3), np.zeros(6)
    chatter, switch = rng.choice([-4.0, 4.0], 6), rng.uniform(0.05, 0.3, 6)
    for k in range(int(seconds / STEP)):
        t = k * STEP
        switch -= STEP
        flip = switch <= 0.0
        chatter[flip] = -chatter[flip]
        switch[flip] = rng.uniform(0.05, 0.3, flip.sum())
        commands = 2.0 * np.sin(0.2 * t + np.arange(6)) + chatter
        working = np.ones(6)
        if t >= dead_from:
            working[dead] = 0.0
        delivered += STEP / 0.1 * (working * commands - delivered)
        omega += STEP * (ARMS @ delivered - DYNAMICS.drag[3:] * np.abs(omega) * omega) / INERTIA
        measured = np.zeros(3) if rates_held else omega + 0.005 * rng.standard_normal(3)
        if monitor is None:
            test.update(measured, commands, STEP)
        else:
            nu[3:] = omega
            monitor.update(t + STEP, nu, commands, STEP, measured)
        if monitor is None and test.suspect() >= 0:
            return test, t + STEP
    return (test if monitor is None else monitor), None


def test_each_motor_drives_one_rate_and_has_a_partner() -> None:
    test = ResponseTest(INERTIA, ARMS)
    assert test.channel.tolist() == [2, 2, 0, 0, 1, 1]             # surge pair: r, sway pair: p, heave pair: q
    assert test.partner.tolist() == [1, 0, 3, 2, 5, 4]
    assert ResponseSettings().lag == DATASHEET_TIME_CONSTANT
    with pytest.raises(ValueError, match="one rate"):
        ResponseTest(INERTIA, np.ones((3, 6)))


@pytest.mark.parametrize("seed", range(3))
def test_healthy_motors_answer_with_a_gain_near_one_and_raise_nothing(seed: int) -> None:
    test, alarm = fly(60.0, seed)
    assert alarm is None
    assert np.all(test.believed)
    assert np.all((test.gain > 0.4) & (test.gain < 1.4)), test.gain      # below 1: the motors' lag is
                                                                          # 0.1 s, the test assumes 0.08


@pytest.mark.parametrize("motor", range(6))
def test_a_dead_motor_asked_for_a_few_newtons_is_isolated(motor: int) -> None:
    test, alarm = fly(40.0, 1, dead=motor, dead_from=20.0)
    assert alarm is not None and alarm > 20.0, alarm
    assert test.suspect() == motor
    assert test.gain[motor] < test.settings.threshold[motor] < test.gain[test.partner[motor]]


def test_rates_that_answer_nothing_raise_nothing() -> None:
    """Both motors of every rate lose their answer at once (a rate input held at zero):
    which one failed cannot be told, so no motor is suspect."""
    test, alarm = fly(30.0, 0, rates_held=True)
    assert alarm is None and np.all(test.gain < 0.1)


def test_collinear_commands_are_not_believed() -> None:
    test = ResponseTest(INERTIA, ARMS)
    rng = np.random.default_rng(0)
    for k in range(1000):
        heave = 5.0 * np.sign(np.sin(7.0 * k * STEP)) + rng.normal(0.0, 0.01)
        test.update(rng.normal(0.0, 0.005, 3), np.array([0, 0, 0, 0, heave, heave]), STEP)
    assert not test.believed[4] and not test.believed[5]
    assert test.gain[4] == test.gain[5] == 1.0


def test_the_monitor_declares_by_the_response_test_before_the_bank_and_restores_it() -> None:
    monitor = ThrusterMonitor(DYNAMICS.mass_diagonal, DYNAMICS.drag, B, MonitorSettings(arming_time=10.0),
                              ResponseTest(INERTIA, ARMS))
    fly(23.5, 2, dead=4, dead_from=20.0, monitor=monitor)
    assert monitor.failed == 4 and monitor.detected_by == RESPONSE_TEST
    assert 20.0 < monitor.detection_time <= 23.5
    bank_alone = ThrusterMonitor(DYNAMICS.mass_diagonal, DYNAMICS.drag, B, MonitorSettings(arming_time=10.0))
    fly(23.5, 2, dead=4, dead_from=20.0, monitor=bank_alone)
    assert bank_alone.failed == -1                      # the few newtons missing are below its noise
    copy = ResponseTest(INERTIA, ARMS)
    copy.restore_internal_state(monitor.response.internal_state())
    for name in ("gain", "believed", "normal", "moment", "below"):
        np.testing.assert_array_equal(getattr(copy, name), getattr(monitor.response, name))

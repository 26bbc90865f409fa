"""Thruster faults (fmus/plant/thruster_fault.py, fault_fmu.py) and their detection and
isolation (fmus/estimator/thruster_monitor.py) on a vehicle simulated here with the
monitor's own nominal model, noise added to its velocity."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics, allocation_matrix
from subjugator.fmus.estimator.thruster_monitor import MonitorSettings, ThrusterMonitor
from subjugator.fmus.plant.fault_fmu import COMMAND_NAMES, SubjugatorThrusterFault
from subjugator.fmus.plant.thruster_fault import DEAD, LOSS_OF_EFFECTIVENESS, STUCK, ThrusterFault

COMMANDS = [10.0, -20.0, 30.0, -40.0, 50.0, -60.0]


@pytest.mark.parametrize("kind, expected", [(LOSS_OF_EFFECTIVENESS, 20.0), (STUCK, -7.0), (DEAD, 0.0)])
def test_each_kind_changes_its_motor_only_from_its_time(kind, expected) -> None:
    fault = ThrusterFault(kind, 5, 60.0, effectiveness=0.4, stuck_value=-7.0)
    assert fault.apply(COMMANDS, 59.99) == COMMANDS
    after = fault.apply(COMMANDS, 60.0)
    assert after[4] == pytest.approx(expected)
    assert after[:4] + after[5:] == COMMANDS[:4] + COMMANDS[5:]


@pytest.mark.parametrize("fault, name", [(ThrusterFault(7), "fault_kind = 7"), (ThrusterFault(DEAD, 0), "fault_motor = 0"),
                                         (ThrusterFault(LOSS_OF_EFFECTIVENESS, 1, effectiveness=1.5),
                                          "fault_effectiveness = 1.5")])
def test_a_fault_that_cannot_be_applied_is_refused_by_name(fault, name) -> None:
    with pytest.raises(ValueError, match=name):
        fault.check(6)


def test_the_fmu_passes_commands_and_kills_its_motor() -> None:
    slave = SubjugatorThrusterFault(instance_name="fault-test")
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_integer([refs["fault_kind"], refs["fault_motor"]], [DEAD, 2])
    slave.set_real([refs["fault_time"]], [0.05])
    slave.set_real([refs[n] for n in COMMAND_NAMES], COMMANDS)
    slave.exit_initialization_mode()
    out = [refs[n] for n in ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")]
    assert slave.get_real(out) == COMMANDS
    slave.do_step(0.0, 0.05)
    assert slave.get_real(out) == COMMANDS
    slave.do_step(0.05, 0.05)
    assert slave.get_real(out) == [10.0, 0.0, 30.0, -40.0, 50.0, -60.0]
    assert slave.get_integer([refs["fault_active"]]) == [1]


def _simulate(fault: ThrusterFault, seed: int, seconds: float = 60.0, noise: float = 0.002):
    """The nominal model (diagonal M, quadratic drag) driven by slowly varying commands of
    40-80 N (a dead motor is then 40 N missing, beyond every threshold), the fault applied,
    the velocity seen with white noise of ``noise`` m/s (rad/s)."""
    dynamics = VehicleDynamics(NOMINAL)
    b = allocation_matrix(NOMINAL)
    monitor = ThrusterMonitor(dynamics.mass_diagonal, dynamics.drag, b,
                              MonitorSettings(arming_time=10.0))
    rng = np.random.default_rng(seed)
    h, nu = 0.01, np.zeros(6)
    phases = rng.uniform(0, 6, 6)
    for k in range(int(seconds / h)):
        t = k * h
        commands = 60.0 + 20.0 * np.sin(0.3 * t + phases)
        delivered = np.array(fault.apply(commands.tolist(), t))
        nu = nu + h * (b @ delivered - dynamics.drag * np.abs(nu) * nu) / dynamics.mass_diagonal
        monitor.update(t + h, nu + noise * rng.standard_normal(6), commands, h)
    return monitor


@pytest.mark.parametrize("seed", range(3))
def test_no_false_alarm_without_a_fault(seed) -> None:
    monitor = _simulate(ThrusterFault(), seed)
    assert monitor.failed == -1 and np.all(monitor.effectiveness == 1.0)


@pytest.mark.parametrize("motor", [1, 3, 5])
def test_a_dead_motor_is_detected_isolated_and_its_effectiveness_is_zero(motor) -> None:
    monitor = _simulate(ThrusterFault(DEAD, motor, 20.0), 0)
    assert monitor.failed == motor - 1
    assert 20.0 < monitor.detection_time < 21.5       # the fast filter (0.5 s) and the persistence (0.2 s)
    assert monitor.effectiveness[motor - 1] < 0.1
    assert np.all(np.delete(monitor.effectiveness, motor - 1) == 1.0)


def test_a_loss_of_effectiveness_is_estimated() -> None:
    monitor = _simulate(ThrusterFault(LOSS_OF_EFFECTIVENESS, 2, 20.0, effectiveness=0.3), 1, seconds=80.0)
    assert monitor.failed == 1
    assert monitor.effectiveness[1] == pytest.approx(0.3, abs=0.1)

"""Fault-injection FMU: a thruster fault (thruster_fault.py) between a controller and a plant.

Its inputs are the six motor commands, ``command_<motor>``, and its outputs the forces
the motors deliver, named as the plant's inputs (``f_xL`` ... ``f_zB``, eq 15), so any
plant that reads the contract's motor forces can sit behind it.  The fault is five
parameters (``fault_kind``, ``fault_motor``, ``fault_time``, ``fault_effectiveness``,
``fault_stuck_value``), set by a system file or ``--set faults.fault_kind=3``; the
Integer output ``fault_active`` is 1 from the fault's start, for the record.  The forces
of a step are those of the step's start: the plant holds them over the step.
"""
from __future__ import annotations

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import MOTOR_MEANINGS, MOTOR_NAMES
from .thruster_fault import KINDS, NONE, ThrusterFault

#: The input of each motor's command.
COMMAND_NAMES = tuple(f"command_{m}" for m in MOTOR_NAMES)


class SubjugatorThrusterFault(SubjugatorSlave):
    """Motor commands in, the forces the (possibly failed) motors deliver out."""

    component = "faults"
    initial_outputs_use_inputs = True
    description = ("Thruster fault injection for Subjugator: loss of effectiveness, stuck or dead, "
                   "of one motor from a given time, between any controller and any plant.")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.commands = self.declare("input", COMMAND_NAMES, [0.0] * 6, "N",
                                     [f"force commanded to the {m}" for m in MOTOR_MEANINGS])
        self.forces = self.declare("output", MOTOR_NAMES, [None] * 6, "N",
                                   [f"force the {m} delivers (its command unless it has failed)"
                                    for m in MOTOR_MEANINGS])
        self.active_flag = self.declare_integers("output", ["fault_active"], [None],
                                                 ["1 from the fault's start, 0 before it or without a fault"])
        kinds = ", ".join(f"{k} = {v}" for k, v in KINDS.items())
        self.declare_integer("fault_kind", NONE, f"the fault: {kinds} (fmus/plant/thruster_fault.py)")
        self.declare_integer("fault_motor", 0, "the failed motor, 1-6 in eq 15's order "
                             "(f_xL, f_xR, f_yT, f_yB, f_zF, f_zB); 0 with no fault")
        self.fault_values = self.declare(
            "parameter", ["fault_time", "fault_effectiveness", "fault_stuck_value"], [0.0, 1.0, 0.0],
            ["s", "1", "N"],
            ["time from which the motor has failed",
             "the factor a motor with a loss of effectiveness (fault_kind = 1) delivers of its command",
             "the force a stuck motor (fault_kind = 2) delivers"])
        self.start_time = 0.0

    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self.start_time = start_time

    def setup(self) -> None:
        time, effectiveness, stuck = (float(v) for v in self.fault_values.get())
        self.fault = ThrusterFault(int(self.fault_kind), int(self.fault_motor), time, effectiveness, stuck)
        try:
            self.fault.check(len(MOTOR_NAMES))
        except ValueError as error:
            raise ModelError(str(error)) from None
        self._publish(self.start_time)

    def step(self, current_time: float, step_size: float) -> None:
        self._publish(current_time)

    def _publish(self, time: float) -> None:
        self.forces.set_floats(self.fault.apply(self.commands.get_floats(), time))
        self.active_flag.set([int(self.fault.active(time))])

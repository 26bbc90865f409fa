"""A thruster fault, free of FMI: what one motor delivers once it has failed.

Three kinds, for motor j (1-6, the order of eq 15) from the time t_f on
(the actuator-fault classes of Blanke, Kinnaert, Lunze and Staroswiecki 2016,
Diagnosis and Fault-Tolerant Control, 3rd ed., section 2.3):

=====  ========================  ===============================================
kind   name                      the force motor j delivers for the command f_j
=====  ========================  ===============================================
0      none                      f_j
1      loss of effectiveness     e f_j, e the factor ``fault_effectiveness`` in
                                 [0, 1] (a fouled or damaged propeller)
2      stuck                     the constant ``fault_stuck_value`` (N), whatever
                                 the command (a jammed speed controller)
3      dead                      0 (no power, a broken shaft)
=====  ========================  ===============================================

Every other motor passes its command through unchanged.  The block sits between any
controller and any plant (its own FMU, fault_fmu.py), so a third party's plant gets
the faults without a change.
"""
from __future__ import annotations

from dataclasses import dataclass

NONE, LOSS_OF_EFFECTIVENESS, STUCK, DEAD = 0, 1, 2, 3
KINDS = {NONE: "none", LOSS_OF_EFFECTIVENESS: "loss of effectiveness", STUCK: "stuck", DEAD: "dead"}


@dataclass(frozen=True)
class ThrusterFault:
    """One fault: its kind (KINDS), the motor (1-6; 0 with kind none), the time it starts
    (s), the factor of a loss of effectiveness and the force of a stuck motor (N)."""

    kind: int = NONE
    motor: int = 0
    time: float = 0.0
    effectiveness: float = 1.0
    stuck_value: float = 0.0

    def check(self, motors: int) -> None:
        """ValueError naming the parameter when the fault cannot be applied."""
        if self.kind not in KINDS:
            known = ", ".join(f"{k} ({v})" for k, v in KINDS.items())
            raise ValueError(f"parameter fault_kind = {self.kind!r}: expected {known}")
        if self.kind != NONE and not 1 <= self.motor <= motors:
            raise ValueError(f"parameter fault_motor = {self.motor!r}: expected a motor 1-{motors} "
                             "(eq 15's order) for a fault")
        if not 0.0 <= self.effectiveness <= 1.0:
            raise ValueError(f"parameter fault_effectiveness = {self.effectiveness!r}: expected a factor in [0, 1]")

    def active(self, time: float) -> bool:
        return self.kind != NONE and time >= self.time

    def apply(self, commands: list[float], time: float) -> list[float]:
        """The forces delivered at ``time`` for the motors' ``commands`` (N)."""
        if not self.active(time):
            return list(commands)
        out = list(commands)
        j = self.motor - 1
        if self.kind == LOSS_OF_EFFECTIVENESS:
            out[j] = self.effectiveness * commands[j]
        elif self.kind == STUCK:
            out[j] = self.stuck_value
        else:
            out[j] = 0.0
        return out

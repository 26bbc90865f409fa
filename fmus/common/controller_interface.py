"""The controller role's own names: the sliding variable s, one per degree of freedom, and
the optional inputs of the motors' effectiveness.

Every controller FMU returns the six motor forces and s (docs/interfaces.md).
These names live here, beside the reference (reference.py) and the vehicle's
state and motor names (vehicle.py), because two sides share them: the
controller FMUs, whose ports fmus/controller/controller_fmu.py declares
(ControllerPorts), and the hardware-in-the-loop wire protocol
(hil_protocol.py), which a board's side reads without any FMU.
"""
from .vehicle import DOF, MOTOR_NAMES

SURFACE_NAMES = tuple(f"s_{d}" for d in DOF)
SURFACE_UNITS = ("m/s",) * 3 + ("rad/s",) * 3
#: The controller FMUs' inputs of the motors' (estimated) effectiveness, for the QP
#: allocation's box: the thruster monitor's outputs of the same names
#: (fmus/estimator/thruster_monitor_fmu.py); a system that connects none leaves them at 1.
EFFECTIVENESS_NAMES = tuple(f"effectiveness_{m}" for m in MOTOR_NAMES)

"""The controller role's own output names: the sliding variable s, one per degree of freedom.

Every controller FMU returns the six motor forces and s (docs/interfaces.md).
These names live here, beside the reference (reference.py) and the vehicle's
state and motor names (vehicle.py), because two sides share them: the
controller FMUs, whose ports fmus/controller/controller_fmu.py declares
(ControllerPorts), and the hardware-in-the-loop wire protocol
(hil_protocol.py), which a board's side reads without any FMU.
"""
from .vehicle import DOF

SURFACE_NAMES = tuple(f"s_{d}" for d in DOF)
SURFACE_UNITS = ("m/s",) * 3 + ("rad/s",) * 3

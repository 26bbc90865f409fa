"""Controller FMU: the PD baseline of eq 16 (law: pd_law.py), the SMC's drop-in.

It has exactly the SMC FMU's interface (ControllerPorts), so a system swaps
one for the other by changing only the controller component's source.  The
s_* outputs carry the PD's error combination s = x_b_dot + (K_p / K_d) x_b.
"""
from __future__ import annotations

from ..common.vehicle_parameters_fmu import declare_vehicle
from .controller_fmu import ControllerFmu, per_dof
from .pd_law import KD, KP, PDController, PDGains
from .allocation import sliding_law_kernel

#: The vehicle parameters the PD needs: the geometry of B (eq 14) and the motor limit.
GEOMETRY = ("length", "width", "thrust_max")


class SubjugatorPD(ControllerFmu):
    """PD baseline controller: reference and state in, motor forces and s out."""

    kernels = (sliding_law_kernel,)
    description = ("PD baseline controller of the Subjugator paper (eq 16), one loop per "
                   "body axis, with the sliding-mode controller's interface.")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.kp = self.declare_gains("kp", KP, per_dof("N/m", "N.m/rad"),
                                     "proportional gain k_p in {dof} (eq 16)")
        self.kd = self.declare_gains("kd", KD, per_dof("N.s/m", "N.m.s/rad"),
                                     "derivative gain k_d in {dof} (eq 16)", exclusive=True)
        self.geometry = declare_vehicle(self, "nominal", only=GEOMETRY)

    def build_law(self) -> PDController:
        values = self.geometry.as_dict()
        length, width, thrust_max = (values[n] for n in GEOMETRY)
        return PDController(PDGains(self.kp.get(), self.kd.get()), length, width, thrust_max,
                            self.allocation_mode())

"""Controller FMU: the PD baseline of eq 16 (fmus/controller/pd_law.py), the SMC's drop-in.

It has exactly the SMC FMU's interface (ControllerPorts), so a system swaps
one for the other by changing only the controller component's source.  The
s_* outputs carry the PD's error combination s = x_b_dot + (K_p / K_d) x_b.
"""
from __future__ import annotations

from ..common.controller_interface import ControllerPorts
from ..common.fmi_slave import SubjugatorSlave
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import DOF
from ..common.vehicle_parameters_fmu import declare_vehicle
from .pd_law import KD, KP, PDController, PDGains
from .sliding_mode import sliding_law_kernel

LINEAR = ("u", "v", "w")
#: The vehicle parameters the PD needs: the geometry of B (eq 14) and the motor limit.
GEOMETRY = ("length", "width", "thrust_max")


class SubjugatorPD(SubjugatorSlave):
    """PD baseline controller: reference and state in, motor forces and s out."""

    component = "controller"
    kernels = (sliding_law_kernel,)
    description = ("PD baseline controller of the Subjugator paper (eq 16), one loop per "
                   "body axis, with the sliding-mode controller's interface.")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.ports = ControllerPorts(self)
        self.kp = self.declare("parameter", [f"kp_{d}" for d in DOF], KP,
                               ["N/m" if d in LINEAR else "N.m/rad" for d in DOF],
                               [f"proportional gain k_p in {d} (eq 16)" for d in DOF],
                               minimum=0.0)
        self.kd = self.declare("parameter", [f"kd_{d}" for d in DOF], KD,
                               ["N.s/m" if d in LINEAR else "N.m.s/rad" for d in DOF],
                               [f"derivative gain k_d in {d} (eq 16)" for d in DOF],
                               minimum=0.0, exclusive=True)
        self.geometry = declare_vehicle(self, "nominal", only=GEOMETRY)

    def setup(self) -> None:
        values = self.geometry.as_dict()
        length, width, thrust_max = (values[n] for n in GEOMETRY)
        self.law = PDController(PDGains(self.kp.get(), self.kd.get()), length, width, thrust_max)
        self._compute()

    def step(self, current_time: float, step_size: float) -> None:
        self._compute()

    def _compute(self) -> None:
        ports = self.ports
        forces, s = self.law.compute(ports.state.get(), ports.pose_reference.get(),
                                     ports.rate_reference.get(), ports.acceleration_reference.get())
        ports.forces.set(forces)
        ports.surface.set(s)

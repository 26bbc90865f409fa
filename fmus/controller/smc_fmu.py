"""Controller FMU: the sliding-mode controller of eqs 17-33."""
from __future__ import annotations

from ..common.controller_interface import ControllerPorts
from ..common.fmi_slave import SubjugatorSlave
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import DOF
from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
from .sliding_mode import (ETA, LAMBDA, PHI, UNCERTAINTY_BOUND, SlidingModeController,
                           SlidingModeGains, sliding_law_kernel)

LINEAR, ANGULAR = ("u", "v", "w"), ("p", "q", "r")


def _per_dof(unit_linear: str, unit_angular: str) -> list[str]:
    return [unit_linear if d in LINEAR else unit_angular for d in DOF]


class SubjugatorSMC(SubjugatorSlave):
    """Sliding-mode controller: reference and state in, motor forces and s out."""

    component = "controller"
    kernels = (sliding_law_kernel,)
    description = ("Slotine sliding-mode controller of the Subjugator paper (eqs 17-33) "
                   "with boundary layer, on the nominal vehicle model.")
    default_experiment = PAPER_EXPERIMENT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.ports = ControllerPorts(self)
        self.lam = self.declare("parameter", [f"lambda_{d}" for d in DOF], LAMBDA, "1/s",
                                [f"sliding-surface slope lambda in {d} (eq 19)" for d in DOF],
                                minimum=0.0, exclusive=True)
        self.eta = self.declare("parameter", [f"eta_{d}" for d in DOF], ETA, _per_dof("N", "N.m"),
                                [f"reaching margin eta in {d} (eq 31)" for d in DOF],
                                minimum=0.0, exclusive=True)
        self.phi = self.declare("parameter", [f"phi_{d}" for d in DOF], PHI,
                                _per_dof("m/s", "rad/s"),
                                [f"boundary-layer thickness phi in {d} (eq 21); 0 = sign function"
                                 for d in DOF], minimum=0.0)
        self.bound = self.declare(
            "parameter", ["uncertainty_bound"], [UNCERTAINTY_BOUND], "1",
            ["bound on |true/nominal - 1| of added mass and drag that the gain K covers (eq 31)"],
            minimum=0.0)
        self.vehicle = declare_vehicle(self, "nominal")

    def setup(self) -> None:
        gains = SlidingModeGains(self.lam.get(), self.eta.get(), self.phi.get(),
                                 float(self.bound.get()[0]))
        self.law = SlidingModeController(vehicle_parameters(self.vehicle), gains)
        self._compute()

    def step(self, current_time: float, step_size: float) -> None:
        self._compute()

    def _compute(self) -> None:
        ports = self.ports
        forces, s = self.law.compute(ports.state.get(), ports.pose_reference.get(),
                                     ports.rate_reference.get(), ports.acceleration_reference.get())
        ports.forces.set(forces)
        ports.surface.set(s)

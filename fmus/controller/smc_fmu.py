"""Controller FMU: the sliding-mode controller of eqs 17-33 (law: sliding_mode.py)."""
from __future__ import annotations

from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
from .controller_fmu import ControllerFmu, per_dof
from .sliding_mode import (APPROACH_RATE, APPROACH_SPEED, ETA, LAMBDA, PHI, UNCERTAINTY_BOUND,
                           SlidingModeController, SlidingModeGains, sliding_law_kernel)


class SubjugatorSMC(ControllerFmu):
    """Sliding-mode controller: reference and state in, motor forces and s out."""

    kernels = (sliding_law_kernel,)
    kernel_checks_real_inputs = True        # sliding_mode_outputs refuses a non-finite input
    description = ("Slotine sliding-mode controller of the Subjugator paper (eqs 17-33) "
                   "with boundary layer, on the nominal vehicle model.")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.lam = self.declare_gains("lambda", LAMBDA, "1/s",
                                      "sliding-surface slope lambda in {dof} (eq 19)", exclusive=True)
        self.eta = self.declare_gains("eta", ETA, per_dof("N", "N.m"),
                                      "reaching margin eta in {dof} (eq 31)", exclusive=True)
        self.phi = self.declare_gains("phi", PHI, per_dof("m/s", "rad/s"),
                                      "boundary-layer thickness phi in {dof} (eq 21); 0 = sign function")
        self.bound = self.declare(
            "parameter", ["uncertainty_bound"], [UNCERTAINTY_BOUND], "1",
            ["bound on |true/nominal - 1| of added mass and drag that the gain K covers (eq 31)"],
            minimum=0.0)
        self.approach = self.declare(
            "parameter", ["approach_speed", "approach_rate"], [APPROACH_SPEED, APPROACH_RATE],
            ["m/s", "rad/s"],
            ["largest speed the sliding surface asks for on the way to the path, |lim(lambda x_b)| "
             "of the linear DOFs (eq 19); 0 = no limit, the printed eq 19",
             "largest angular rate the sliding surface asks for, the same for p q r; 0 = no limit"],
            minimum=0.0)
        self.vehicle = declare_vehicle(self, "nominal")

    def build_law(self) -> SlidingModeController:
        approach_speed, approach_rate = self.approach.get()
        gains = SlidingModeGains(self.lam.get(), self.eta.get(), self.phi.get(),
                                 float(self.bound.get()[0]), float(approach_speed), float(approach_rate))
        return SlidingModeController(vehicle_parameters(self.vehicle), gains, self.allocation_mode())

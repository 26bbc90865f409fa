"""Controller FMU: the sliding-mode controller of eqs 17-33 (law: sliding_mode.py)."""
from __future__ import annotations

import numpy as np

from ..common.fmi_slave import ModelError
from ..common.vehicle import VehicleDynamics
from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
from .controller_fmu import ControllerFmu, per_dof
from .integral_action import (DISTURBANCE_BOUND, INTEGRAL_RATE, REACHING_SURFACE, REACHING_TIME,
                              eta_from_bounds)
from .qp_allocation import FAULT_PRIORITY_WEIGHTS, PRIORITY_WEIGHTS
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
        # After the vehicle, so that the earlier variables keep their value references.
        self.integral_rate = self.declare_gains(
            "integral_rate", INTEGRAL_RATE, "1/s",
            "rate omega_I at which the disturbance estimate removes a constant offset in {dof}; "
            "0 = no integral action (fmus/controller/integral_action.py)")
        self.disturbance_bound = self.declare_gains(
            "disturbance_bound", DISTURBANCE_BOUND, per_dof("N", "N.m"),
            "bound D on the disturbance the model does not hold in {dof}: the clamp of the "
            "estimate, and part of eta when eta_source = 1 (eq 31)")
        self.reaching_surface = self.declare_gains(
            "reaching_surface", REACHING_SURFACE, per_dof("m/s", "rad/s"),
            "largest |s(0)| in {dof} that eta (eta_source = 1) brings to s = 0 within reaching_time")
        self.reaching = self.declare("parameter", ["reaching_time"], [REACHING_TIME], "s",
                                     ["time within which eta (eta_source = 1) brings s to 0 (eq 33)"],
                                     minimum=0.0, exclusive=True)
        self.qp_weights = self.declare_gains(
            "qp_weight", PRIORITY_WEIGHTS, "1",
            "priority weight w of the {dof} residual in the QP allocation (allocation = 4; "
            "fmus/controller/qp_allocation.py)", exclusive=True)
        self.qp_fault_weights = self.declare_gains(
            "qp_fault_weight", FAULT_PRIORITY_WEIGHTS, "1",
            "priority weight w of the {dof} residual in the QP allocation once a motor is declared "
            "failed (an effectiveness_<motor> below 1)", exclusive=True)
        self.declare_integer("eta_source", 0, "where eta comes from: 0 = the eta_<dof> parameters, "
                             "1 = derived from the bounds, eta = D + M S / t_r "
                             "(eq 31; fmus/controller/integral_action.py)")

    def build_law(self) -> SlidingModeController:
        approach_speed, approach_rate = self.approach.get()
        nominal = vehicle_parameters(self.vehicle)
        gains = SlidingModeGains(self.lam.get(), self.derived_eta(nominal), self.phi.get(),
                                 float(self.bound.get()[0]), float(approach_speed), float(approach_rate),
                                 tuple(self.integral_rate.get()), tuple(self.disturbance_bound.get()),
                                 tuple(self.qp_weights.get()), tuple(self.qp_fault_weights.get()))
        return SlidingModeController(nominal, gains, self.allocation_mode())

    def derived_eta(self, nominal) -> np.ndarray:
        """eta: the parameters eta_<dof>, or D + M S / t_r from the bounds (eta_source)."""
        if self.eta_source == 0:
            return np.asarray(self.eta.get(), float)
        if self.eta_source != 1:
            raise ModelError(f"parameter eta_source = {self.eta_source!r}: expected 0 (the eta_<dof> "
                             "parameters) or 1 (derived from the bounds)")
        return eta_from_bounds(VehicleDynamics(nominal).mass_diagonal, self.disturbance_bound.get(),
                               self.reaching_surface.get(), float(self.reaching.get()[0]))

    def step(self, current_time: float, step_size: float) -> None:
        self.law.advance(step_size)          # the disturbance estimate over the step just ended
        super().step(current_time, step_size)

    def internal_state(self) -> dict:
        return {"disturbance_estimate": self.law.disturbance.estimate.tolist(),
                "surface": self.law._surface.tolist()}

    def restore_internal_state(self, state: dict) -> None:
        self.law.disturbance.estimate = np.array(state["disturbance_estimate"], float)
        self.law._surface = np.array(state["surface"], float)

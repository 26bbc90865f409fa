"""Controller FMU: the feedback-linearising cascaded PD (law: flpd_law.py), the SMC's drop-in.

It has exactly the SMC FMU's interface (ControllerPorts); the s_* outputs carry
the velocity loop's error nu - nu_r.  Its allocation default is moments first.
"""
from __future__ import annotations

from ..common.vehicle_parameters_fmu import declare_vehicle, vehicle_parameters
from .allocation import sliding_law_kernel
from .controller_fmu import ControllerFmu
from .flpd_law import (DEFAULT_ALLOCATION, K_POSE, K_VELOCITY, RATE_LIMIT, SPEED_LIMIT, CascadedPDController,
                       CascadeGains)


class SubjugatorFLPD(ControllerFmu):
    """Feedback-linearising cascaded PD: reference and state in, motor forces and s out."""

    kernels = (sliding_law_kernel,)
    default_allocation = DEFAULT_ALLOCATION
    description = ("Feedback-linearising cascaded PD on the nominal vehicle model: a pose loop asking a "
                   "velocity loop for a velocity, moments allocated first; the SMC's interface.")

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.k_pose = self.declare_gains("k_pose", K_POSE, "1/s",
                                         "pose-loop gain in {dof}: velocity asked per unit of pose error")
        self.k_velocity = self.declare_gains("k_velocity", K_VELOCITY, "1/s",
                                             "velocity-loop gain in {dof}: acceleration asked per unit of "
                                             "velocity error")
        self.limits = self.declare(
            "parameter", ["speed_limit", "rate_limit"], [SPEED_LIMIT, RATE_LIMIT], ["m/s", "rad/s"],
            ["largest linear speed the pose loop asks for; 0 = no limit",
             "largest angular rate the pose loop asks for, each of p q r; 0 = no limit"], minimum=0.0)
        self.vehicle = declare_vehicle(self, "nominal")

    def build_law(self) -> CascadedPDController:
        speed, rate = self.limits.get()
        gains = CascadeGains(self.k_pose.get(), self.k_velocity.get(), float(speed), float(rate))
        return CascadedPDController(vehicle_parameters(self.vehicle), gains, self.allocation_mode())

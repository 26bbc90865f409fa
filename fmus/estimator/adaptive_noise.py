"""The adaptive EKF's process noise of the vehicle states, derived from the plants'
disturbance and scaled per preset by the factors the tuning procedure chose."""
from __future__ import annotations

from ..common.plant_effects import DISTURBANCE_STD, DISTURBANCE_TIME
from ..common.vehicle import NOMINAL, VehicleParameters, mass_matrix_diagonal


def disturbance_process_noise(std=DISTURBANCE_STD, time_constant: float = DISTURBANCE_TIME,
                              vehicle: VehicleParameters = NOMINAL) -> tuple[float, ...]:
    """The acceleration-noise density Q_i (m^2/s^3, rad^2/s^3) of the plant's band-limited
    disturbance (plant_effects.DISTURBANCE_STD, N and N.m, and DISTURBANCE_TIME, s).

    A first-order Gauss-Markov force of standard deviation sigma and time constant T has
    the power spectral density 2 sigma^2 T / (1 + (omega T)^2) (two-sided), so over times
    long against T it acts as white noise of density 2 sigma^2 T (N^2 s); divided by the
    DOF's mass (rigid plus added, paper eq 10, of the nominal vehicle) it is an
    acceleration of density Q_i = 2 sigma_i^2 T / M_i^2 (Brown and Hwang, Introduction
    to Random Signals and Applied Kalman Filtering, 4th ed., 2012, ch. 2).  With the
    realistic levels (1 N, 0.2 N.m, 1.5 s): 4.3e-4, 2.3e-4, 2.3e-4 m^2/s^3 and 4.6e-3,
    1.2e-4, 1.3e-4 rad^2/s^3 (roll's is the largest: its inertia, 5.1 kg m^2, is)."""
    mass = mass_matrix_diagonal(vehicle)
    return tuple(float(2.0 * s * s * time_constant / (m * m)) for s, m in zip(std, mass))


#: Q of the vehicle states derived from the plants' disturbance (the unmodelled forces the
#: adaptive, DVL and realistic systems' plants have), as a white density.
DISTURBANCE_Q = disturbance_process_noise()
#: Per preset, the factors on the disturbance's noise and on the 20 % thrust uncertainty that
#: make it consistent.  The DVL presets' factors, on DISTURBANCE_Q, were chosen by
#: `make tune-adaptive` (Nelder-Mead over the tuning scenarios of its plant; objective: the
#: share of instants the 20-run NEES is inside its 95 % band; results/tuning/adaptive_*/
#: result.json): Q is a fraction of the white density because the disturbance is
#: band-limited, 2 sigma^2 T / (1 + (omega T)^2) at the filter's bandwidth.  Preset 0 models
#: the disturbance as Gauss-Markov states (adaptive_presets.NO_DVL) and its factor, on their
#: variance, is 1: the disturbance as the plants have it, untuned.
NOISE_FACTORS = {"no_dvl": (1.0, 0.0), "dvl": (0.12, 0.0017), "realistic": (0.28, 0.072)}
#: The presets whose factors are their tuning result (a test checks them against result.json).
TUNED_PRESETS = ("dvl", "realistic")


def tuned_q(preset: str) -> tuple[float, ...]:
    """DISTURBANCE_Q times ``preset``'s factor."""
    return tuple(NOISE_FACTORS[preset][0] * q for q in DISTURBANCE_Q)

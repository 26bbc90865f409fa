"""The adaptive EKF's presets: the structure and noise choices of each (AdaptiveConfig), one
per plant it is meant for (no DVL, DVL, realistic); the filter is adaptive_kalman.py."""
from __future__ import annotations

import math
from dataclasses import dataclass

from ..common.plant_effects import DISTURBANCE_STD, DISTURBANCE_TIME
from ..common.sensor_models import COMPASS_BIAS, GYRO_BIAS
from ..common.thruster_model import DATASHEET_TIME_CONSTANT
from ..common.vehicle import DOF
from .adaptive_noise import NOISE_FACTORS, tuned_q

#: One log scale on every axis' added mass and drag (the paper's hydro_scale, Figs 8-9).
GLOBAL_SCALE = (("log_scale", "both", "uvwpqr"),)
#: Separate log scales of drag and added mass on the axes the DVL and the gyro observe
#: (u v w r); roll and pitch, barely excited, keep the nominal model.
SPLIT_SCALES = tuple((f"log_{what}_{d}", what, d) for what in ("drag", "added") for d in "uvwr")

#: The paper EKF's acceleration-noise densities (fmus/estimator/ekf_fmu.py PROCESS_NOISE,
#: m^2/s^3 u v w, rad^2/s^3 p q r; a test checks they are equal).
PAPER_PROCESS_NOISE = (1e-6, 1e-6, 1e-4, 1e-4, 1e-4, 1e-4)


@dataclass(frozen=True)
class AdaptiveConfig:
    """The structure and noise choices of one preset (units in the comments)."""

    name: str
    scales: tuple = GLOBAL_SCALE          # (state name, "both" | "drag" | "added", DOFs)
    scale_std: tuple = (1.0,)             # 1; prior sigma of each log scale
    estimate_current: bool = False
    estimate_gyro_bias: bool = False
    estimate_compass_bias: bool = False
    force_bias_dofs: tuple = ()           # DOFs with a force-bias state
    coriolis: bool = False                # Fossen's C_RB and C_A terms of the nominal masses
    thruster_time_constant: float = 0.0   # s; nominal first-order thruster lag (0: none)
    reverse_thrust_ratio: float = 1.0     # 1; reverse over forward thrust at one command (the motor's curve)
    process_noise: tuple = PAPER_PROCESS_NOISE   # m^2/s^3 (u v w), rad^2/s^3 (p q r)
    thrust_uncertainty: float = 0.0       # 1; relative sigma of each motor's actual thrust
    thrust_error_time: float = 0.2        # s; correlation time T_f of that thrust error
    current_walk: float = 5e-5            # m^2/s^3; random walk (the mean current is unknown), as
                                          # 2 sigma^2 / T_c of a 0.05 m/s, 100 s Gauss-Markov
    current_std: float = 0.2              # m/s; prior sigma of each current component
    gyro_bias_std: float = GYRO_BIAS[0]                   # rad/s; prior sigma: the gyro's
    gyro_bias_walk: float = math.sqrt(GYRO_BIAS[1])       # rad/s/sqrt(s): the gyro's
    compass_bias_std: float = COMPASS_BIAS[0]             # rad; prior sigma: the compass's
    compass_bias_walk: float = math.sqrt(COMPASS_BIAS[1])  # rad/sqrt(s): the compass's
    force_bias_std: float = 10.0          # N (N.m); prior sigma
    force_bias_walk: float = 0.1          # N/sqrt(s) (N.m/sqrt(s))
    consider_states: tuple = ()           # never corrected (Schmidt-Kalman)
    consider_drag: tuple = ()             # DOFs whose drag log scale enters only the reported P
    consider_drag_std: float = 0.0        # 1; prior sigma of those log scales
    disturbance_dofs: tuple = ()          # DOFs whose unmodelled force is a Gauss-Markov state
    disturbance_std: tuple = DISTURBANCE_STD   # N (u v w), N.m (p q r); its stationary sigma, per DOF
    disturbance_time: float = DISTURBANCE_TIME  # s; its correlation time T
    statistical_drag: bool = False        # drag gains of A statistically linearised over P (Gelb 6.2)


#: Prior sigma of preset 0's considered surge and sway drag log scales (1): a factor
#: e^0.2 = 1.22 at one sigma, so a plant with 25 % more surge drag (ln 1.25 = 1.1 sigma;
#: tests/external/test_third_party_plant.py) is inside the filter's stated uncertainty.
#: Not more: the analysis is first order in theta_c, and at 0.3 the matched twin's NEES
#: (drags drawn from this prior) rose to 14.8, above its 95 % band (results/realism/README.md).
NO_DVL_AXIS_DRAG_STD = 0.2
#: Preset 0, no DVL: one global log scale with a wide prior (0.5-4 within 1.4 sigma), the
#: paper EKF's sensors.  A drag mismatch of one axis is not observable without a DVL, so the
#: surge and sway drag log scales are consider parameters: the estimate and its gain are
#: those of the filter without them, and the published covariance adds what those unknown
#: drags do to the error (``AdaptiveEKF.reported_covariance``).  A heave force bias (weight
#: minus buoyancy) is estimated: without it a 10 % mass offset made the heave NEES 20 times
#: its mean (tuning set).  The plants' unmodelled forces (plant_effects.DISTURBANCE_STD,
#: DISTURBANCE_TIME) are six Gauss-Markov states, of variance sigma^2 times NOISE_FACTORS,
#: rather than white noise of their low-frequency density: at the gyro's 100 Hz the white
#: model holds 2 sigma^2 T where the force has 2 sigma^2 T / (1 + (omega T)^2), which left
#: the rates' errors at 0.56 of their variance and the gyro's NIS coloured.  The drag's
#: gain in A is statistically linearised: at station the estimate's |u| is near 0 while
#: the true vehicle, pushed by those forces, moves, and its drag damps the error (the
#: classical Jacobian left the surge and sway errors at 0.15 of their variance after 40 s).
#: Observability (docs/observability.md, gyro+tilt+compass+depth): north and east, surge and
#: sway velocity and the current are unobservable, and heading only with the compass bias.
NO_DVL = AdaptiveConfig(name="no_dvl", consider_drag=("u", "v"), consider_drag_std=NO_DVL_AXIS_DRAG_STD,
                        force_bias_dofs=("w",), process_noise=(0.0,) * 6, disturbance_dofs=DOF,
                        disturbance_std=tuple(NOISE_FACTORS["no_dvl"][0] ** 0.5 * s for s in DISTURBANCE_STD),
                        statistical_drag=True)
#: Preset 1, with a DVL: drag scales estimated (prior a factor 1.65), added-mass scales
#: as consider states (prior 20 %: only the dive excites them), the NED current, Q and
#: the thrust uncertainty (design choice 3) x its NOISE_FACTORS.
#: Observability (docs/observability.md, +DVL): north and east unobservable (drift bounded by
#: the DVL's noise), heading only with the compass bias; the current observable.
DVL = AdaptiveConfig(
    name="dvl", scales=SPLIT_SCALES, scale_std=(0.5,) * 4 + (0.2,) * 4,
    consider_states=tuple(s[0] for s in SPLIT_SCALES if s[1] == "added"),
    estimate_current=True, thrust_uncertainty=0.2 * NOISE_FACTORS["dvl"][1], process_noise=tuned_q("dvl"))
#: The reverse-thrust ratio of preset 2's motor curve: Blue Robotics' T200 datasheet at 16 V,
#: 4.1 kgf full reverse against 5.25 kgf full forward.  Without it the filter took a reverse
#: command's thrust at face value, and with the PD, whose heave and surge commands change
#: sign more often than the SMC's, its u, w and z errors were twice their variance (held-out
#: `realistic`, 20 seeds; with the plant's reverse ratio set to 1 they were at their variance).
REVERSE_THRUST_RATIO = 4.1 / 5.25
#: Preset 2, realistic: the DVL preset plus what a real vehicle has: gyro biases
#: (estimated; prior and walk those of the gyro FMU, sensor_models.GYRO_BIAS), the compass
#: bias (a consider state: unobservable without position fixes; prior and walk the
#: compass FMU's, sensor_models.COMPASS_BIAS), force biases in heave, roll
#: and pitch, Fossen's Coriolis terms, the datasheet's thruster lag (thruster_model) and reverse-thrust
#: ratio; Q and the
#: thrust uncertainty (the thrusters' dead zone, reverse asymmetry, lag error) x its
#: NOISE_FACTORS.
#: Observability (docs/observability.md): with a DVL as preset 1; with a USBL, LBL or GPS fix
#: every state, compass bias included, surge and sway only weakly (drag damps them first).
REALISTIC = AdaptiveConfig(
    name="realistic", scales=SPLIT_SCALES, scale_std=(0.5,) * 4 + (0.2,) * 4,
    consider_states=("compass_bias",) + tuple(s[0] for s in SPLIT_SCALES if s[1] == "added"),
    estimate_current=True, estimate_gyro_bias=True, estimate_compass_bias=True,
    force_bias_dofs=("w", "p", "q"), coriolis=True, thruster_time_constant=DATASHEET_TIME_CONSTANT,
    reverse_thrust_ratio=REVERSE_THRUST_RATIO,
    thrust_uncertainty=0.2 * NOISE_FACTORS["realistic"][1], process_noise=tuned_q("realistic"))
PRESETS = (NO_DVL, DVL, REALISTIC)

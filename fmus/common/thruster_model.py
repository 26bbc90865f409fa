"""The plant's two thruster models, and the constants of the second, chosen once.

The plant (fmus/plant/plant_fmu.py) turns each motor's saturated command f into a
target thrust f_t through a jump dead zone (f_t = 0 for |f| < thruster_deadband, f
itself above it) and a reverse ratio, and then into the actual thrust f by the model
``thruster_model`` selects (the equations are in plant_effects_kernel.py):

* 0, a first-order lag: f_dot = (f_t - f) / T, T = ``thruster_time_constant`` (0: the
  thrust is the target at once).  A low-order stand-in for a thruster, the same time
  constant at every thrust;
* 1, a quadratic propeller with motor dynamics, the one-state model of Yoerger, Cooke
  and Slotine (IEEE J. Oceanic Eng. 15(3), 1990, 167-178): propeller speed Omega
  (rad/s), J Omega_dot = tau_m - C_q Omega |Omega|, thrust f = C_t Omega |Omega|, with
  the motor torque commanded in proportion to the target, tau_m = (C_q / C_t) f_t, so
  that the steady thrust is the command.  Its response is slower at small thrust: from
  rest, f(t) = f_t tanh^2(t / tau) with tau = J / (C_q Omega_t), Omega_t =
  sqrt(f_t / C_t), so the rise time grows as 1 / sqrt(f_t) (Yoerger et al.'s finding:
  the thruster limits the closed loop most at small commands).

The propeller's constants are those of an assumed propeller, not a measured one (the
paper gives none): a 0.1 m propeller with the zero-advance (bollard) coefficients K_T =
0.4 and K_Q = 0.05 of the open-water convention T = K_T rho n^2 D^4, Q = K_Q rho n^2 D^5
(n in rev/s; values of the order of small ducted ROV thrusters at zero advance), so
C_t = K_T rho D^4 / (2 pi)^2 and C_q = K_Q rho D^5 / (2 pi)^2.  Full thrust (107 N) is
then at 325 rad/s (3100 rpm).  The inertia J (rotor, propeller and entrained water) is
chosen so that a step from rest to full thrust reaches 63 % in 0.1 s, the realistic
first-order lag's time constant (plant_effects.REALISTIC): the two models then agree at
full thrust and differ where Yoerger's does, at small thrust.
"""
from __future__ import annotations

import math

from .vehicle import RHO_WATER, THRUST_MAX

#: thruster_model values.
FIRST_ORDER_LAG = 0
QUADRATIC_PROPELLER = 1
THRUSTER_MODELS = {FIRST_ORDER_LAG: "first-order lag", QUADRATIC_PROPELLER: "quadratic propeller with motor dynamics"}

#: m, the assumed propeller diameter.
PROPELLER_DIAMETER = 0.1
#: 1, the assumed bollard thrust and torque coefficients K_T and K_Q.
BOLLARD_THRUST_COEFFICIENT = 0.4
BOLLARD_TORQUE_COEFFICIENT = 0.05
#: N.s2/rad2, C_t of f = C_t Omega |Omega|.
THRUST_COEFFICIENT = BOLLARD_THRUST_COEFFICIENT * RHO_WATER * PROPELLER_DIAMETER ** 4 / (2.0 * math.pi) ** 2
#: N.m.s2/rad2, C_q of the propeller torque C_q Omega |Omega|.
TORQUE_COEFFICIENT = BOLLARD_TORQUE_COEFFICIENT * RHO_WATER * PROPELLER_DIAMETER ** 5 / (2.0 * math.pi) ** 2
#: rad/s, the propeller speed at full thrust.
FULL_THRUST_SPEED = math.sqrt(THRUST_MAX / THRUST_COEFFICIENT)
#: s, the 63 % rise time of a step from rest to full thrust that fixes J.
FULL_THRUST_RISE_TIME = 0.1
#: tanh^2(x) = 1 - 1/e at x = this: the 63 % point of f_t tanh^2(t / tau).
RISE_63 = math.atanh(math.sqrt(1.0 - math.exp(-1.0)))
#: kg.m2, J: rotor, propeller and entrained water.
MOTOR_INERTIA = FULL_THRUST_RISE_TIME * TORQUE_COEFFICIENT * FULL_THRUST_SPEED / RISE_63
#: s, the first-order time constant that the models of the vehicle in the estimator and the
#: thruster monitor assume for the motors: the T200 datasheet's step response, not the
#: plant's (its 0.1 s, above, is the truth they do not know).
DATASHEET_TIME_CONSTANT = 0.08


def rise_time_constant(target: float, thrust_coefficient: float = THRUST_COEFFICIENT,
                       torque_coefficient: float = TORQUE_COEFFICIENT, inertia: float = MOTOR_INERTIA) -> float:
    """tau of the propeller model's response from rest to ``target`` N, f_t tanh^2(t / tau)."""
    return inertia / (torque_coefficient * math.sqrt(abs(target) / thrust_coefficient))

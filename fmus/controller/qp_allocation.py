"""Weighted least-squares control allocation as a box-constrained QP, solved by DAQP.

The demanded wrench tau (eq 13) is given to the six motors by

    minimise   sum_i w_i^2 ((B u - tau)_i / c_i)^2  +  rho sum_j (u_j / T)^2
    subject to -e_j T <= u_j <= e_j T                              (j = 1..6)

(Fossen 2011, Handbook of Marine Craft Hydrodynamics and Motion Control,
section 12.3, on constrained allocation as a quadratic programme; Harkegard 2003, Backstepping and control allocation with applications to flight
control, ch. 5, weighted least-squares allocation).  u is the force each motor
*delivers*, B is eq 14's allocation matrix, T the thrust limit (107 N, IV.B),
e_j in [0, 1] the motor's effectiveness (1 healthy, 0 dead; an estimate from a
fault detector where there is one), and c_i the wrench capacity of DOF i,
c_i = T sum_j |B_ij|, which makes the residuals dimensionless so that the
weights w_i say only what gives first.  The command sent to motor j is
u_j / e_j (the force that delivers u_j on a motor of effectiveness e_j), and 0
for a dead motor.  While tau is within the motors' reach the QP returns B u = tau
up to the regularisation rho (1e-6, so that the allocation is unique when a motor
is dead); beyond it, the DOFs of low weight give first.

The weights, one place (PRIORITY_WEIGHTS), dimensionless (the residual is in
units of the DOF's capacity):

====  ======  ==================================================================
DOF   w_i     why
====  ======  ==================================================================
Z     1000    depth: the heave pair also carries pitch, and a lost depth is a
              lost mission (and a surfaced or grounded vehicle)
N     1000    heading: the surge pair also carries surge; the heading decides
              where every later metre goes
K, M  10      roll and pitch: the restoring moment (eq 12) holds them with no
              thrust, so they yield before depth and heading
X, Y  1       surge and sway: yield first; a slower approach is the cheapest
              loss
====  ======  ==================================================================

Once a motor is declared failed (an effectiveness below 1), the allocation switches to
FAULT_PRIORITY_WEIGHTS (allocation.Allocator holds a QP for each set):

====  ======  ==================================================================
DOF   w_i     why
====  ======  ==================================================================
Z     1000    depth, as before
X, Y  10      surge and sway: the path
K, M, 1       roll, pitch and heading yield first: with a heave motor dead no
N             allocation holds the pitch (30-40 deg), and at that pitch a surge
              pair asked to hold the heading first alternates between its limits
              while the vehicle falls behind its path
====  ======  ==================================================================

They were chosen among eight sets on the front heave motor dead at 90 s on
realistic_fdi.ssd, seeds 100-104 (orchestration/studies/thruster_faults.py has the
figures); results/thruster_faults measures them on the fault at 60 s, seeds 0-19.

A weight ratio of 100 (10^4 in the cost) makes the priority nearly strict: with
one heave motor dead, a depth demand of 80 N is met to 0.01 % while the pitch
moment it brings is left to the restoring moment; with the surge pair saturated
by a demand for more X and N than it has, N is met to 0.1 N.m before X gets
what is left (tests/unit/test_qp_allocation.py checks the order).

The problem's Hessian depends on B, the weights and rho only, so it is formed once
(:class:`QpAllocator`); each call forms the linear term from tau and the bounds
from e.  DAQP (Arnstrom, Bemporad and Axehill, "A dual active-set solver for
embedded quadratic programming using recursive LDL' updates", IEEE TAC 67(8),
2022) is an active-set method: it ends at the exact minimiser (to round-off), so
the forces depend on tau and e alone, not on the calls before, and every host of
the FMU computes the same forces.  (OSQP, an ADMM method, stops at a tolerance
from a warm start and an adapted step size that carry over between calls; on
random demands its forces were up to 14 N from the minimiser and differed with
the call history, which made two FMI hosts disagree by 45 N within 6 s.)  The
solve time is in results/benchmarks/qp_allocation.md.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

#: Priority weights w_i of the residual of each DOF (X Y Z K M N), dimensionless
#: (table above): depth and heading first, roll and pitch next, surge and sway last.
PRIORITY_WEIGHTS = (1.0, 1.0, 1000.0, 10.0, 10.0, 1000.0)
#: The weights once a motor is declared failed (second table): depth first, then surge and
#: sway, the attitude last.
FAULT_PRIORITY_WEIGHTS = (10.0, 10.0, 1000.0, 1.0, 1.0, 1.0)
#: Regularisation rho of the motor forces, dimensionless (forces in units of T): makes
#: the QP strictly convex when a dead motor leaves B's columns short of a basis.
REGULARISATION = 1e-6
#: DAQP's exit flags that carry a minimiser: 1 optimal, 2 optimal with soft constraints.
SOLVED = (1, 2)


def _daqp():
    """The daqp module, imported where the QP allocation is used (only that mode needs it)."""
    try:
        import daqp
    except ImportError as error:                  # pragma: no cover - daqp is a dependency
        raise ImportError("the QP allocation needs the package daqp (pip install daqp)") from error
    return daqp


class QpAllocator:
    """The allocation QP of one vehicle: its Hessian formed once, solved exactly at every call."""

    def __init__(self, allocation: np.ndarray, thrust_max: float,
                 weights: Sequence[float] = PRIORITY_WEIGHTS,
                 regularisation: float = REGULARISATION) -> None:
        b = np.asarray(allocation, float)
        motors = b.shape[1]
        self.thrust_max = float(thrust_max)
        capacity = self.thrust_max * np.abs(b).sum(axis=1)
        # The QP's variable is x = u / T (in [-e_j, e_j]) and its residual rows are scaled by
        # w_i / c_i, so that every entry of the problem is of order one to a hundred.
        self._row_scale = np.asarray(weights, float) / capacity                 # w_i / c_i, 1/N
        weighted = self._row_scale[:, None] * b * self.thrust_max                # D B T
        self._demand_to_linear = -2.0 * weighted.T * self._row_scale             # tau -> q
        self._hessian = 2.0 * (weighted.T @ weighted) + 2.0 * regularisation * np.eye(motors)
        self._no_rows = np.zeros((0, motors))     # simple bounds only: DAQP's first n bounds
        self._sense = np.zeros(motors, dtype=np.int32)
        self._solve = _daqp().solve
        self.effectiveness = np.ones(motors)
        self.last_status = ""
        self.last_info = None

    def set_effectiveness(self, effectiveness: Sequence[float]) -> None:
        """The (estimated) effectiveness e_j of each motor, each clipped into [0, 1]:
        the box of the next solve is +-e_j T."""
        self.effectiveness = np.clip(np.asarray(effectiveness, float), 0.0, 1.0)

    def delivered(self, tau: np.ndarray) -> np.ndarray:
        """The forces u (N) the motors deliver for the demanded wrench ``tau`` (N, N.m)."""
        x, _, flag, info = self._solve(self._hessian, self._demand_to_linear @ np.asarray(tau, float),
                                       self._no_rows, self.effectiveness.copy(), -self.effectiveness,
                                       self._sense.copy())
        self.last_info = info                # iterations, solve time (the benchmark reads them)
        self.last_status = "solved" if flag in SOLVED else f"exit flag {flag}"
        if flag not in SOLVED or not np.all(np.isfinite(x)):
            raise ArithmeticError(f"QP allocation failed: DAQP exit flag {flag}")
        x = np.minimum(np.maximum(x, -self.effectiveness), self.effectiveness)   # the solver's round-off
        return self.thrust_max * x

    def commands(self, tau: np.ndarray) -> np.ndarray:
        """The forces (N) to command, u_j / e_j within +-T (0 for a dead motor)."""
        delivered = self.delivered(tau)
        live = self.effectiveness > 0.0
        command = np.zeros_like(delivered)
        command[live] = delivered[live] / self.effectiveness[live]
        return np.minimum(np.maximum(command, -self.thrust_max), self.thrust_max)

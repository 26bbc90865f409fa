"""Control allocation under saturation: a demanded force and moment tau as six motor forces.

Eq 14 maps the motor forces to the body-frame wrench, tau = B f, and B is
regular, so f = B^-1 tau is the allocation while every motor stays inside
its 107 N.  Outside, something has to give, and what gives decides what the
vehicle does.  Clipping each motor on its own (mode ``clip``) changes the
direction of B f: when the two surge motors are demanded +180 N and +60 N
(forward and a yaw moment) both clip to +107 N and the yaw moment is lost;
on the paper's scenario both surge motors sat at +107 N from 1.3 s to 7 s
while the heading error was 50-80 deg.  The other modes keep the direction
(Fossen 2011, Handbook of Marine Craft Hydrodynamics and Motion Control,
section 12.3, on allocation with actuator limits; Durham 1993, Constrained
control allocation, J. Guidance Control Dyn. 16(4), on keeping the direction
of the demanded moment):

========  ====================  ================================================
value     name                  achieved wrench B f, for the demand tau = [F; T]
========  ====================  ================================================
0         ``clip``              B sat(B^-1 tau): each motor clipped on its own
1         ``scale``             a tau, a in (0, 1] the largest that fits: the
                                whole 6-D demand scaled, its direction kept
2         ``moments_first``     [a F; T]: the moment in full and the force scaled
                                to the capacity left (if the moment alone does not
                                fit, [0; b T]); both directions kept
3         ``pairs``             each independent group of motors scaled on its
                                own, as ``scale`` does the whole: for Subjugator
                                the three pairs, so B f = [a_s X, a_w Y, a_h Z,
                                a_w K, a_h M, a_s N] with a_s (surge pair), a_w
                                (sway pair), a_h (heave pair) in (0, 1]
4         ``qp``                the weighted least-squares QP of qp_allocation.py:
                                B f = tau where it fits, and beyond, the DOFs of
                                low priority weight give first (depth and heading
                                last); each motor within its effectiveness times
                                its limit
========  ====================  ================================================

Why ``pairs``: eq 14's B is block-diagonal.  The surge pair alone gives X and N,
the sway pair Y and K, the heave pair Z and M; no motor serves two pairs.  A
demand beyond one pair (the 4 m dive of the paper's start saturates the heave
pair) is then no reason to cut the others: ``scale`` multiplies all six
components by the one a of the most loaded motor, and so slowed the surge and
the turn while the vehicle dived.  ``pairs`` cuts each pair by its own a, so
every component of B f still keeps its sign, and each pair's force and moment
their ratio, which is all the sliding analysis uses per DOF (docs/equations.md,
"Saturation").  The groups are read from B^-1 (sliding_law_kernel.motor_groups),
so a vehicle whose motors are all coupled gets ``scale``.

``pairs`` is the default of both controllers (the SMC and the PD).  At the
gains tuned for ``scale`` (lambda 3 and 2 1/s, eta 150 N and 35 N.m, approach
speed 2 m/s) it lowered the SMC's ITAE with truth feedback on the Jacobi
master from 65.6 to 61.6 m s^2 and brought the heading within 10 deg at 3.44
against 3.56 s; the SMC was then tuned again for it (sliding_mode.py).  At
those gains (truth feedback, Jacobi): ``pairs`` 56.9 m s^2 and the heading within
10 deg at 3.69 s, ``scale`` 66.8 and 3.93 s, ``clip`` 50.7 and 7.91 s,
``moments_first`` 83.9 and 2.53 s.
``moments_first`` turns the vehicle sooner (heading within 10 deg at 2.2 s
against 3.6 s on the paper's scenario, with ``scale``'s gains) but starves the
translation while it turns (ITAE 601 against 567 m s^2 with the EKF, 93
against 66 with truth feedback on the Jacobi master;
results/robustness/smc_tuning_saturation/).  No mode makes a motor exceed the limit.  The
computation of modes 0-3 is the kernel's ``allocate`` (sliding_law_kernel.py), which
the SMC's kernel calls directly; ``qp`` keeps its problem's Hessian and the motors'
effectiveness between steps, so it is an :class:`Allocator` object held by each law, run
on the kernel's unsaturated B^-1 tau.
"""
from __future__ import annotations

import numpy as np

from ..common.compiled import compiled_or_source
from . import sliding_law_kernel as _sliding_law_kernel_source
from .qp_allocation import FAULT_PRIORITY_WEIGHTS, PRIORITY_WEIGHTS, QpAllocator

#: The allocation, written in the kernel sliding_law_kernel.py (compiled where the build could).
sliding_law_kernel = compiled_or_source(_sliding_law_kernel_source)

CLIP = 0
SCALE = 1
MOMENTS_FIRST = 2
PAIRS = 3
QP = 4
#: The modes the kernel computes (stateless, exact): value and name.
KERNEL_MODES = {CLIP: "clip", SCALE: "scale", MOMENTS_FIRST: "moments_first", PAIRS: "pairs"}
#: Each mode's value and name (the FMUs' Integer parameter ``allocation`` takes the value).
MODES = {**KERNEL_MODES, QP: "qp"}
#: The default of both controller FMUs (see the module docstring).
DEFAULT_MODE = PAIRS
#: The FMU parameter's description, listing the values.
DESCRIPTION = ("control allocation under motor saturation: 0 = clip each motor on its own, "
               "1 = scale the whole demanded force and moment, 2 = moment first, force scaled "
               "to the capacity left, 3 = scale each independent motor group (pair) on its own "
               "4 = weighted least-squares QP with priorities, depth and heading first "
               "(fmus/controller/allocation.py)")


def check_mode(mode: int) -> int:
    """``mode`` as an int if it is one of MODES; ValueError naming the values otherwise."""
    if isinstance(mode, (int, np.integer)) and not isinstance(mode, bool) and int(mode) in MODES:
        return int(mode)
    known = ", ".join(f"{k} ({v})" for k, v in MODES.items())
    raise ValueError(f"{mode!r} is no allocation mode; expected {known}")


def allocate(tau: np.ndarray, allocation_inverse: np.ndarray, thrust_max: float,
             mode: int = DEFAULT_MODE) -> np.ndarray:
    """Motor forces (N) for the demanded wrench ``tau`` (N, N.m; eq 13), each within
    +-``thrust_max``, by one of the kernel's modes (KERNEL_MODES; the QP has a state:
    :class:`Allocator`)."""
    if check_mode(mode) not in KERNEL_MODES:
        raise ValueError(f"allocation mode {mode} ({MODES[mode]}) keeps a solver: use Allocator")
    return sliding_law_kernel.allocate(np.ascontiguousarray(tau, float),
                                       np.ascontiguousarray(allocation_inverse, float),
                                       float(thrust_max), int(mode))


class Allocator:
    """The allocation of one law in one mode: the kernel's for modes 0-3; for ``qp``, a
    QpAllocator with the healthy priorities ``weights`` and one with ``fault_weights``,
    used once any motor's effectiveness is below 1 (both set up here, once)."""

    def __init__(self, allocation_inverse: np.ndarray, thrust_max: float, mode: int = DEFAULT_MODE,
                 weights=PRIORITY_WEIGHTS, fault_weights=FAULT_PRIORITY_WEIGHTS) -> None:
        self.mode = check_mode(mode)
        self.allocation_inverse = np.ascontiguousarray(allocation_inverse, float)
        self.thrust_max = float(thrust_max)
        self.allocation_matrix = np.linalg.inv(self.allocation_inverse)            # B of eq 14
        qp = self.mode == QP
        self.healthy = QpAllocator(self.allocation_matrix, self.thrust_max, weights) if qp else None
        self.faulty = QpAllocator(self.allocation_matrix, self.thrust_max, fault_weights) if qp else None
        self.qp = self.healthy                                       # the QP in use

    def set_effectiveness(self, effectiveness: np.ndarray) -> None:
        """The motors' (estimated) effectiveness for the QP's box, and the priorities it
        calls for; a no-op in the kernel's modes, and when it has not changed (so the
        solver is updated only on a change)."""
        if self.qp is None:
            return
        effectiveness = np.clip(np.asarray(effectiveness, float), 0.0, 1.0)
        self.qp = self.healthy if np.all(effectiveness >= 1.0) else self.faulty
        if not np.array_equal(effectiveness, self.qp.effectiveness):
            self.qp.set_effectiveness(effectiveness)

    def __call__(self, tau: np.ndarray) -> np.ndarray:
        """Motor forces (N) for the demanded wrench ``tau`` (N, N.m)."""
        if self.qp is None:
            return allocate(tau, self.allocation_inverse, self.thrust_max, self.mode)
        return self.qp.commands(tau)

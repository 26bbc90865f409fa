"""Thruster fault detection and isolation by a residual bank on the nominal model, free of FMI.

Why a residual per motor: eq 14's B is regular, so a force the motors fail to deliver,
Delta f = f_delivered - f_commanded, shows in the body wrench as B Delta f and can be
mapped back to the motors one by one.  From the fed-back velocity nu (the estimator's)
and the commands f held over each step of h seconds, the nominal model (eqs 9-11,
M and D diagonal) gives the wrench the motors did not deliver as

    r(t + h) = M (nu(t + h) - nu(t)) / h + D(nu(t)) nu(t) - B f(t)      (N, N.m)
    Delta f^ = B^-1 r                                                  (N, per motor)

(the parity-space residual of Chow and Willsky 1984, IEEE TAC 29(7); Blanke et al.
2016, Diagnosis and Fault-Tolerant Control, 3rd ed., ch. 6).  Delta f^ also holds
what the model leaves out (buoyancy, restoring moments, a current's drag) and the
estimate's noise.  Two first-order filters separate them: a fast one (time constant
``fast_time``, the detection's) and a slow one (``slow_time``, the unmodelled part's
baseline); the test statistic of motor j is the fast minus the slow mean,

    g_j = LP_fast(Delta f^_j) - LP_slow(Delta f^_j),

and motor j is declared failed when |g_j| stays above its threshold T_j (N) for
``persistence`` seconds while it is the largest |g_j| / T_j of all motors (isolation:
the fault of one motor shows in its own residual; the others' stay near zero).  T_j
differ because the noise does: it is the estimated velocity's, differentiated and times
the DOF's mass (83 kg in surge, 115 kg in sway and heave).  The decision is latched: a
failed motor stays failed.  The bank is armed from ``arming_time`` on: before, the
approach to the path (motors saturated, the thrusters' lag) is not what it watches for.

Its effectiveness, the factor e_j of what it delivers, is then estimated by least
squares with forgetting over the steps after the decision, from the command and the
delivered force f_j + (Delta f^_j - baseline_j) (the baseline frozen at the decision):

    e_j = sum f_j (f_j + Delta f^_j - b_j) / sum f_j^2       within [0, 1]

(a dead motor gives 0, a stuck one about 0 when its commands are large); until enough
command has passed (``sum f_j^2`` of at least ``excitation`` N^2 s) it is 0, the safe
assumption for the QP allocation's box (fmus/controller/qp_allocation.py).

With the measured body rates (a gyro's), a second test decides beside the bank: the
response test of thruster_response.py, which sees a motor that no longer answers its
command in the rate it drives, while the force it fails to deliver is still small.
Whichever test holds first decides; ``detected_by`` says which (``RESIDUAL_BANK``,
``RESPONSE_TEST``).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .thruster_response import ResponseTest

#: The decision's defaults: a fast filter of 0.5 s, a slow one of 20 s, thresholds held for
#: 0.2 s, armed from 30 s.  The thresholds are 1.5 times the largest |g_j| of six fault-free
#: 300 s runs of realistic_faults.ssd after 30 s (19.6 N surge, 11.3 N sway, 7.4 N heave;
#: results/thruster_faults/README.md has the 20-seed check).  2000 N^2 s of command (20 N
#: for 5 s) before an effectiveness other than 0 is believed.
FAST_TIME = 0.5
SLOW_TIME = 20.0
THRESHOLD = (30.0, 30.0, 17.0, 17.0, 11.0, 11.0)
PERSISTENCE = 0.2
ARMING_TIME = 30.0
EXCITATION = 2000.0
#: The forgetting time of the effectiveness estimate, s.
FORGETTING_TIME = 10.0
#: detected_by: no decision yet, the residual bank's, the response test's.
UNDECIDED, RESIDUAL_BANK, RESPONSE_TEST = 0, 1, 2


@dataclass(frozen=True)
class MonitorSettings:
    fast_time: float = FAST_TIME        # s
    slow_time: float = SLOW_TIME        # s
    threshold: tuple = THRESHOLD        # N, one per motor
    persistence: float = PERSISTENCE    # s
    arming_time: float = ARMING_TIME    # s
    excitation: float = EXCITATION      # N^2 s


class ThrusterMonitor:
    """The residual bank of six motors on a diagonal nominal model."""

    def __init__(self, mass: np.ndarray, drag: np.ndarray, allocation: np.ndarray,
                 settings: MonitorSettings = MonitorSettings(), response: ResponseTest | None = None) -> None:
        self.mass = np.asarray(mass, float)
        self.drag = np.asarray(drag, float)
        self.allocation = np.asarray(allocation, float)
        self.allocation_inverse = np.linalg.inv(self.allocation)
        self.settings = settings
        motors = self.allocation.shape[1]
        self.fast = np.zeros(motors)
        self.slow = np.zeros(motors)
        self.above = np.zeros(motors)           # s each |g_j| has been the largest above the threshold
        self.failed = -1                        # the isolated motor (0-5), -1 none
        self.detection_time = float("nan")
        self.detected_by = UNDECIDED
        self.response = response                # the response test, if the rates are measured
        self.effectiveness = np.ones(motors)
        self._baseline = np.zeros(motors)
        self._moment = np.zeros((2, motors))    # sum f (f + Delta f - b), sum f^2, with forgetting
        self._previous: np.ndarray | None = None   # nu at the last update
        self.statistic = np.zeros(motors)

    def update(self, time: float, velocity: np.ndarray, commands: np.ndarray, step_size: float,
               rates: np.ndarray | None = None) -> None:
        """One step: ``velocity`` nu at ``time`` (the end of the step), the ``commands``
        held over the step that ends there, and the measured body ``rates`` (p, q, r) at
        ``time`` for the response test (ignored without one)."""
        velocity = np.asarray(velocity, float)
        commands = np.asarray(commands, float)
        if self.response is not None and rates is not None and step_size > 0.0:
            self.response.update(rates, commands, step_size)
        if self._previous is None or step_size <= 0.0:
            self._previous = velocity
            return
        nu, f = self._previous, commands
        residual = self.mass * (velocity - nu) / step_size + self.drag * np.abs(nu) * nu - self.allocation @ f
        missing = self.allocation_inverse @ residual                          # Delta f^, N per motor
        s = self.settings
        self.fast += min(step_size / s.fast_time, 1.0) * (missing - self.fast)
        self.slow += min(step_size / s.slow_time, 1.0) * (missing - self.slow)
        self.statistic = self.fast - self.slow
        if self.failed < 0 and time >= s.arming_time:
            self._decide(time, step_size)
        elif self.failed >= 0:
            self._estimate(f, missing, step_size)
        self._previous = velocity

    def _decide(self, time: float, step_size: float) -> None:
        size = np.abs(self.statistic) / np.asarray(self.settings.threshold, float)
        largest = int(np.argmax(size))
        for j in range(size.size):
            held = j == largest and size[j] > 1.0
            self.above[j] = self.above[j] + step_size if held else 0.0
        suspect = self.response.suspect() if self.response is not None else -1
        if suspect >= 0:
            self._declare(suspect, time, RESPONSE_TEST)
        elif self.above[largest] >= self.settings.persistence:
            self._declare(largest, time, RESIDUAL_BANK)

    def _declare(self, motor: int, time: float, test: int) -> None:
        self.failed, self.detection_time, self.detected_by = motor, time, test
        self._baseline = self.slow.copy()
        self.effectiveness[motor] = 0.0

    def _estimate(self, f: np.ndarray, missing: np.ndarray, step_size: float) -> None:
        j = self.failed
        keep = max(0.0, 1.0 - step_size / FORGETTING_TIME)
        delivered = f[j] + missing[j] - self._baseline[j]
        self._moment[:, j] = keep * self._moment[:, j] + step_size * np.array([f[j] * delivered, f[j] * f[j]])
        if self._moment[1, j] >= self.settings.excitation:
            self.effectiveness[j] = float(np.clip(self._moment[0, j] / self._moment[1, j], 0.0, 1.0))

"""The thruster monitor's response test: does each motor's command show in the angular
rates the gyro measures?  Free of FMI; thruster_monitor.py decides with it.

Why a second test.  The residual bank (thruster_monitor.py) sees the force a motor fails
to deliver on average; a heave motor that dies while it is asked for 1-2 N on average is
1-2 N missing, below that bank's noise, for seconds.  The sliding-mode command is never
still, though: it moves by several newtons within a second, and each motor's moment arm
(eq 14's B) puts that movement into one body rate the gyro measures (the surge pair
into r, the sway pair into p, the heave pair into q).  A healthy motor's command shows
in its rate with gain 1; a dead or stuck one's does not.  The test is the least-squares
gain of that response, per motor: an estimate of its effectiveness from the measured
rates, not from the estimator, whose model assumes that every motor delivers.

Per rate channel c (p, q, r) and motor j of its pair, from eq 9's rotational rows with
M diagonal, the expected angular acceleration of motor j is a_cj = B_cj lag(f_j) / M_c
(lag: the motors' first-order response, ``lag`` s).  Both sides of

    dw_c/dt = sum_j e_j a_cj + d_c          (d_c: restoring moments, drag, disturbances)

pass the filter 1 / (s + 1/T) (a state-variable filter; Young 1981, Automatica 17(1)),
which needs no derivative of the measured rate:

    y_c = w_c - LP_T(w_c)   (a high-pass of the measured rate)
    x_cj: dx/dt = a_cj - x / T

and, less their slow means (``baseline_time``: what d_c holds that is slow), the gains
e_j of the pair solve the 2 x 2 normal equations of least squares with exponential
forgetting (``window_time``; Ljung 1999, System Identification, ch. 11).  The estimate
is believed only while the pair is excited and its two regressors are not collinear
(``excitation``: each x_cj's mean square at least that, and the sine of the angle between
them at least ``separation``).

A motor is suspect when its believed gain has stayed below its threshold for
``persistence`` seconds while its partner's (the other motor of its rate) has not: a
fault of one motor leaves the other's response whole, and when both gains fall at once
(a large transient, a saturated command, in which the rate answers what the regression
does not model) the test cannot tell which, and says nothing; the residual bank still
watches.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..common.thruster_model import DATASHEET_TIME_CONSTANT

#: The test's defaults (ResponseSettings), chosen on six fault-free 300 s runs of
#: realistic_faults.ssd and on dead motors 1, 3, 5 and 6 at 60 s, all with seeds 100-105,
#: which the study (seeds 0-19, orchestration/studies/thruster_faults.py) does not use.
#: The filter's 0.05 s keeps the band where the commands move and the closed loop's own
#: answer to the rates is small (with 0.25 s a healthy heave motor's median gain was 0.56,
#: with 0.05 s 0.89); the least squares forget over 1 s.  Each threshold is half the
#: smallest gain of its pair held for 0.3 s in the fault-free runs, rounded down to 0.01
#: (surge 0.19, sway 0.17, heave 0.29).
FILTER_TIME = 0.05
BASELINE_TIME = 5.0
WINDOW_TIME = 1.0
RESPONSE_THRESHOLD = (0.09, 0.09, 0.08, 0.08, 0.14, 0.14)
RESPONSE_PERSISTENCE = 0.3
#: (rad/s)^2 and 1: the least mean square of a regressor, and the least sine of the
#: angle between a pair's, for a gain to be believed.
EXCITATION = 1e-6
SEPARATION = 0.3


@dataclass(frozen=True)
class ResponseSettings:
    filter_time: float = FILTER_TIME            # s, T of the state-variable filter
    baseline_time: float = BASELINE_TIME        # s, the slow mean taken off both sides
    window_time: float = WINDOW_TIME            # s, the forgetting time of the least squares
    threshold: tuple = RESPONSE_THRESHOLD       # 1, per motor: the gain below which it is suspect
    persistence: float = RESPONSE_PERSISTENCE   # s, how long it must stay below
    lag: float = DATASHEET_TIME_CONSTANT        # s, the motors' first-order time constant
    excitation: float = EXCITATION              # (rad/s)^2, the least mean square of a regressor
    separation: float = SEPARATION              # 1, the least sine of the angle between a pair's regressors


class ResponseTest:
    """The response gains of six motors from the three measured body rates.

    ``inertia``: M's rotational diagonal (kg m^2, added mass included); ``arms``: eq 14's
    rotational rows of B (3 x 6, m).  Each motor has its moment in one row (its channel).
    """

    def __init__(self, inertia: np.ndarray, arms: np.ndarray, settings: ResponseSettings = ResponseSettings()) -> None:
        self.inertia = np.asarray(inertia, float)
        self.arms = np.asarray(arms, float)
        self.settings = settings
        motors = self.arms.shape[1]
        self.channel = np.argmax(np.abs(self.arms), axis=0)            # the rate each motor drives
        pairs = [np.flatnonzero(self.channel == c) for c in range(self.arms.shape[0])]
        if any(len(p) != 2 for p in pairs) or np.any(np.count_nonzero(self.arms, axis=0) != 1):
            raise ValueError("the response test needs each motor's moment in one rate, two motors a rate")
        self.pairs = np.array(pairs)                 # (3, 2): the motors of each rate
        self.partner = np.empty(motors, dtype=np.intp)          # the other motor of each one's rate
        self.partner[self.pairs[:, 0]], self.partner[self.pairs[:, 1]] = self.pairs[:, 1], self.pairs[:, 0]
        self._arm = self.arms[self.channel, np.arange(motors)]      # B_cj of each motor's rate, m
        self._inertia = self.inertia[self.channel]                  # M_c of each motor's rate, kg m^2
        self._threshold = np.asarray(settings.threshold, float)
        self.lagged = np.zeros(motors)
        self.regressor = np.zeros(motors)           # x_cj, rad/s
        self.rate_mean = np.zeros(3)                # LP_T of the measured rates
        self.slow = np.zeros(motors + 3)            # slow means of x and y
        self.normal = np.zeros((3, 2, 2))           # per channel: mean of x x^T
        self.moment = np.zeros((3, 2))              # per channel: mean of x y
        self.gain = np.ones(motors)                 # e_j, 1 where not believed
        self.believed = np.zeros(motors, bool)
        self.below = np.zeros(motors)               # s each believed gain has been below the threshold
        self._started = False

    def update(self, rates: np.ndarray, commands: np.ndarray, step_size: float) -> None:
        """One step: the measured body ``rates`` (p, q, r) at its end, the ``commands``
        (N) held over it."""
        s, h = self.settings, step_size
        rates = np.asarray(rates, float)
        if not self._started:
            self.rate_mean[:] = rates
            self._started = True
        self.lagged += min(h / s.lag, 1.0) * (np.asarray(commands, float) - self.lagged)
        acceleration = self._arm * self.lagged / self._inertia
        self.regressor += h * (acceleration - self.regressor / s.filter_time)
        self.rate_mean += min(h / s.filter_time, 1.0) * (rates - self.rate_mean)
        signals = np.concatenate([self.regressor, rates - self.rate_mean])
        self.slow += min(h / s.baseline_time, 1.0) * (signals - self.slow)
        x, y = (signals - self.slow)[:-3], (signals - self.slow)[-3:]
        forget = min(h / s.window_time, 1.0)
        pair_x = x[self.pairs]                                       # (3, 2)
        self.normal += forget * (pair_x[:, :, None] * pair_x[:, None, :] - self.normal)
        self.moment += forget * (pair_x * y[:, None] - self.moment)
        self._solve()
        low = self.believed & (self.gain < self._threshold)
        partner_low = low[self.partner]
        self.below = np.where(low & ~partner_low, self.below + h, 0.0)

    def _solve(self) -> None:
        """Each rate's 2 x 2 normal equations, where the pair is excited and separated."""
        a, b = self.normal, self.moment
        first, second, cross = a[:, 0, 0], a[:, 1, 1], a[:, 0, 1]
        determinant = first * second - cross * cross
        settings = self.settings
        separated = ((first >= settings.excitation) & (second >= settings.excitation)
                     & (determinant >= settings.separation ** 2 * first * second))
        numerators = np.stack([second * b[:, 0] - cross * b[:, 1], first * b[:, 1] - cross * b[:, 0]], axis=1)
        gains = np.divide(numerators, determinant[:, None], out=np.ones((3, 2)), where=separated[:, None])
        self.gain[self.pairs] = gains
        self.believed[self.pairs] = separated[:, None]

    def suspect(self) -> int:
        """The motor whose gain has stayed below the threshold for the persistence time
        (the lowest gain if both of a pair have), or -1."""
        held = np.flatnonzero(self.below >= self.settings.persistence)
        return int(held[np.argmin(self.gain[held])]) if held.size else -1

    def internal_state(self) -> dict:
        """What a restored FMU state needs to go on as this test would (JSON-ready)."""
        return {name: getattr(self, name).tolist() for name in _STATE} | {"started": self._started}

    def restore_internal_state(self, state: dict) -> None:
        for name in _STATE:
            setattr(self, name, np.array(state[name], dtype=bool if name == "believed" else float))
        self._started = bool(state["started"])


#: The arrays that are the test's state.
_STATE = ("lagged", "regressor", "rate_mean", "slow", "normal", "moment", "gain", "believed", "below")

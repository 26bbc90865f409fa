"""Absolute position aiding of the adaptive EKF: USBL, LBL and GPS fixes, each fused by an
extended-Kalman update with NIS gating, on the filter's x, P and consider sensitivity.

The measurement models are fmus/common/sensor_models.py's, the same functions the sensor
FMUs measure with: USBL range, bearing and elevation from the transceiver; LBL slant
ranges to the beacons; GPS north and east.  The update is the Joseph form (Bucy and
Joseph 1968; Bar-Shalom, Li and Kirubarajan 2001, eq 5.2.3-18), its gain zero on the
consider states (Schmidt), the consider sensitivity S+ = (I - K H) S (Bierman 1977,
ch. VIII), as the kernel's own update (adaptive_flow_kernel_update.py).

Gating (Bar-Shalom, Li and Kirubarajan 2001, section 2.3 and 5.4): a fix whose normalised
innovation squared r' S^-1 r exceeds the chi-square quantile of probability
:data:`GATE_PROBABILITY` for its dimension is an outlier and is not fused; the
innovation covariance is that of the reported covariance P + S Sigma_c S' (what the
filter claims to know).  A USBL fix is gated as one 3-vector (a multipath return
corrupts range and angles together), an LBL interrogation range by range.

A gate can lock the filter out: once its estimate has drifted beyond the gate (a plant
unlike its model, no DVL), every fix is rejected and the drift grows unchecked.  After
:data:`LOCKOUT` gated fixes in a row of one sensor the next one is fused with the
fading-memory step of Fagin (1964; Simon 2006, "Optimal State Estimation", section 7.4):
P is scaled by NIS / gate first, so that the fix sits on the gate and pulls the estimate
back; its count is a fused one.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..common.rigid_body_kernel import wrap_angle
from ..common.sensor_models import (slant_range_jacobian, slant_ranges, usbl_jacobian, usbl_measurement,
                                    usbl_noise_std)

#: The probability inside each gate.
GATE_PROBABILITY = 0.999
#: chi-square quantiles at GATE_PROBABILITY for 1-4 degrees of freedom (Abramowitz and Stegun, table 26.8).
GATE = {1: 10.828, 2: 13.816, 3: 16.266, 4: 18.467}
#: Gated fixes in a row of one sensor after which the next is fused with a fading-memory step.
LOCKOUT = 3
#: Position of north, east, down in the state (eq 2).
POSITION = slice(6, 9)


@dataclass
class AidingCounts:
    """Fixes fused and gated (rejected as outliers) per aiding sensor, since initialisation."""

    fused: dict = field(default_factory=lambda: {"usbl": 0, "lbl": 0, "gps": 0})
    gated: dict = field(default_factory=lambda: {"usbl": 0, "lbl": 0, "gps": 0})
    in_a_row: dict = field(default_factory=lambda: {"usbl": 0, "lbl": 0, "gps": 0})    # gated, consecutively


@dataclass(frozen=True)
class AidingModel:
    """What the filter assumes of the aiding sensors (the system binds the sensors' values)."""

    transceiver: np.ndarray          # USBL transceiver, NED m
    usbl_std: tuple                  # (range m, range per m 1, angle rad)
    beacons: np.ndarray              # LBL beacons, k x 3 NED m
    lbl_std: float                   # m per range
    lbl_sound_speed_std: float       # 1; the relative sound-speed uncertainty, a range-proportional sigma
    gps_std: float                   # m per axis


def update(ekf, residual: np.ndarray, h_position: np.ndarray, variance: np.ndarray,
           mode: str = "gate") -> float | None:
    """Fuse one fix into ``ekf`` (an AdaptiveEKF): H is zero but on the position states.
    ``mode`` "gate": only if its NIS is inside the gate; "fuse": whatever its NIS; "fade":
    P scaled by NIS / gate first where the NIS is beyond the gate.  Returns the NIS, or
    None for a gated fix (nothing changed)."""
    n = ekf.n
    h = np.zeros((len(residual), n))
    h[:, POSITION] = h_position
    noise = np.diag(variance)
    innovation = h @ ekf.reported_covariance() @ h.T + noise
    nis = float(residual @ np.linalg.solve(innovation, residual))
    gate = GATE[len(residual)]
    if mode == "gate" and nis > gate:
        return None
    if mode == "fade" and nis > gate:
        ekf.P = ekf.P * (nis / gate)
    gain = np.linalg.solve(h @ ekf.P @ h.T + noise, h @ ekf.P).T * ekf.gain_mask[:, None]
    ekf.x = ekf.x + gain @ residual
    reduce = np.eye(n) - gain @ h
    ekf.P = reduce @ ekf.P @ reduce.T + gain @ noise @ gain.T
    if ekf.n_consider:
        ekf.sensitivity = reduce @ ekf.sensitivity
    ekf.outputs = ekf.current_outputs()
    return nis


def _usbl(ekf, model: AidingModel, fix: np.ndarray, mode: str) -> bool:
    position = ekf.x[POSITION]
    predicted = usbl_measurement(position, model.transceiver)
    residual = np.asarray(fix, float) - predicted
    residual[1] = wrap_angle(residual[1])
    std = usbl_noise_std(predicted[0], *model.usbl_std)
    return update(ekf, residual, usbl_jacobian(position, model.transceiver), std ** 2, mode) is not None


def _lbl_range(ekf, model: AidingModel, k: int, measured: float, mode: str) -> bool:
    beacon = model.beacons[k:k + 1]
    position = ekf.x[POSITION]
    predicted = slant_ranges(position, beacon)
    variance = model.lbl_std ** 2 + (model.lbl_sound_speed_std * predicted) ** 2
    return update(ekf, np.array([measured]) - predicted, slant_range_jacobian(position, beacon), variance,
                  mode) is not None


def _gps(ekf, model: AidingModel, fix: np.ndarray, mode: str) -> bool:
    h = np.zeros((2, 3))
    h[0, 0] = h[1, 1] = 1.0
    residual = np.asarray(fix, float) - ekf.x[6:8]
    return update(ekf, residual, h, np.full(2, model.gps_std ** 2), mode) is not None


class Fix:
    """One aiding fix (``kind`` usbl, lbl or gps), a callable that fuses it into a filter.

    It is gated at its first fusion, at its own instant, and counted then; a re-run (a later
    delayed fix rewinds the filter, fmus/estimator/delayed_fusion.py) fuses what was accepted
    as it was then, ungated, so that one fix is one decision and one count."""

    def __init__(self, kind: str, model: AidingModel, values: np.ndarray, counts: AidingCounts,
                 replied: np.ndarray | None = None) -> None:
        self.kind, self.model, self.values, self.counts = kind, model, np.asarray(values, float), counts
        #: The parts of the fix: LBL's beacons that replied, one part otherwise.
        self.parts = list(np.flatnonzero(replied)) if kind == "lbl" else [0]
        #: How each part was fused at its first fusion (None: gated), for the re-runs.
        self.modes: list[str | None] | None = None

    def _fuse_part(self, ekf, part: int, mode: str) -> bool:
        if self.kind == "usbl":
            return _usbl(ekf, self.model, self.values, mode)
        if self.kind == "gps":
            return _gps(ekf, self.model, self.values, mode)
        return _lbl_range(ekf, self.model, part, float(self.values[part]), mode)

    def __call__(self, ekf) -> None:
        if self.modes is None:
            self.modes = []
            for part in self.parts:
                mode = "fade" if self.counts.in_a_row[self.kind] >= LOCKOUT else "gate"
                fused = self._fuse_part(ekf, part, mode)
                self.modes.append(("fuse" if mode == "gate" else mode) if fused else None)
                self.counts.in_a_row[self.kind] = 0 if fused else self.counts.in_a_row[self.kind] + 1
                self.counts.fused[self.kind] += fused
                self.counts.gated[self.kind] += not fused
            return
        for part, mode in zip(self.parts, self.modes):
            if mode is not None:
                self._fuse_part(ekf, part, mode)

"""The sensors' mathematics, written once: shipped in every sensor FMU (fmus/sensor/) and
in the estimator that fuses them (fmus/estimator/position_aiding.py), so that what a
sensor measures and what the filter believes it measures are one function.

* pressure to depth: p = p_atm + rho g z (hydrostatics, Fossen 2011 section 4.1),
  the pressure quantised to the transducer's resolution;
* USBL: range, bearing and elevation of the vehicle from a transceiver at a known NED
  position (Milne 1983, "Underwater Acoustic Positioning Systems", ch. 2): bearing
  atan2(dy, dx) from north, elevation atan2(dz, horizontal range), positive down;
* LBL: slant ranges to seabed beacons at known positions (Milne 1983, ch. 3), a
  sound-speed error c_true / c_assumed scaling every range;
* DVL bottom lock: a two-state Markov chain per ping (lost with probability
  1 - exp(-rate T), regained with 1 - exp(-T / mean outage)), and no lock above the
  DVL's range or below its minimum altitude;
* a sampling clock (samples at t0 + k T, or at every step), and a latency queue
  that releases each sample ``latency`` after its sampling instant.

Each measurement function h(p) has its Jacobian dh/dp beside it (the estimator's H).
"""
from __future__ import annotations

import math
from collections import deque

import numpy as np

#: Standard gravity, m/s^2.
GRAVITY = 9.81
#: Sea-level atmospheric pressure, Pa.
ATMOSPHERE = 101325.0
#: The rate gyro's bias: turn-on sigma (rad/s) and random-walk density (rad^2/s^3) of an
#: industrial MEMS gyro (0.1 deg/s turn-on, rate random walk 1e-5 rad/s/sqrt(s); the
#: class of Analog Devices' ADIS16470 datasheet).
GYRO_BIAS = (0.002, 1e-10)
#: The compass's bias: the residual sigma after hard- and soft-iron calibration, 0.5 deg (rad),
#: and its drift with the motor currents, density 4e-8 rad^2/s (2e-4 rad/sqrt(s)).
COMPASS_BIAS = (math.radians(0.5), 4e-8)
#: The default transceiver: on the surface, 10 m north and 5 m west of the circle's centre.
TRANSCEIVER = (10.0, -5.0, 0.0)
#: The default beacons: the corners of a 30 m square around the circle, on a 10 m seabed.
BEACONS = ((15.0, 15.0, 10.0), (15.0, -15.0, 10.0), (-15.0, -15.0, 10.0), (-15.0, 15.0, 10.0))
BEACON_COUNT = len(BEACONS)


def depth_from_pressure(pressure: float, density: float, atmosphere: float = ATMOSPHERE,
                        gravity: float = GRAVITY) -> float:
    """z = (p - p_atm) / (rho g): the inverse of hydrostatic pressure."""
    return (pressure - atmosphere) / (density * gravity)


def pressure_at_depth(depth: float, density: float, atmosphere: float = ATMOSPHERE,
                      gravity: float = GRAVITY) -> float:
    """p = p_atm + rho g z (Pa)."""
    return atmosphere + density * gravity * depth


def quantised(value: float, resolution: float) -> float:
    """``value`` rounded to the nearest multiple of ``resolution`` (0: unchanged)."""
    return value if resolution <= 0.0 else resolution * round(value / resolution)


def usbl_measurement(position: np.ndarray, transceiver: np.ndarray) -> np.ndarray:
    """[range, bearing, elevation] of ``position`` from ``transceiver`` (NED, m; rad)."""
    d = np.asarray(position, float) - np.asarray(transceiver, float)
    horizontal = math.hypot(d[0], d[1])
    return np.array([math.sqrt(horizontal * horizontal + d[2] * d[2]), math.atan2(d[1], d[0]),
                     math.atan2(d[2], horizontal)])


def usbl_jacobian(position: np.ndarray, transceiver: np.ndarray) -> np.ndarray:
    """d[range, bearing, elevation]/d[x, y, z] (3 x 3)."""
    dx, dy, dz = np.asarray(position, float) - np.asarray(transceiver, float)
    h2 = max(dx * dx + dy * dy, 1e-12)
    h = math.sqrt(h2)
    r2 = max(h2 + dz * dz, 1e-12)
    r = math.sqrt(r2)
    return np.array([[dx / r, dy / r, dz / r],
                     [-dy / h2, dx / h2, 0.0],
                     [-dz * dx / (h * r2), -dz * dy / (h * r2), h / r2]])


def usbl_noise_std(slant_range: float, range_std: float, range_std_per_m: float,
                   angle_std: float) -> np.ndarray:
    """The standard deviations of [range, bearing, elevation]: the range's grows linearly with
    range (sound-speed and timing error scale with the path), the angles' are constant, so
    the position error across the beam grows as range x angle."""
    return np.array([range_std + range_std_per_m * slant_range, angle_std, angle_std])


def slant_ranges(position: np.ndarray, beacons: np.ndarray) -> np.ndarray:
    """Distances from ``position`` to each row of ``beacons`` (NED, m)."""
    return np.linalg.norm(np.asarray(beacons, float) - np.asarray(position, float), axis=1)


def slant_range_jacobian(position: np.ndarray, beacons: np.ndarray) -> np.ndarray:
    """d(ranges)/d[x, y, z]: the unit vectors from each beacon to the vehicle."""
    d = np.asarray(position, float) - np.asarray(beacons, float)
    return d / np.maximum(np.linalg.norm(d, axis=1), 1e-9)[:, None]


def lock_step(locked: bool, uniform: float, loss_rate: float, outage_mean: float, period: float) -> bool:
    """Bottom lock at the next ping, as a two-state Markov chain: lost with probability
    1 - exp(-rate T), regained with probability 1 - exp(-T / mean outage)."""
    if locked:
        return not (loss_rate > 0.0 and uniform < 1.0 - math.exp(-loss_rate * period))
    return uniform < 1.0 - math.exp(-period / outage_mean)


class SampleClock:
    """Sampling instants t0 + k T (k = 1, 2, ...), or one at every step when T is 0."""

    def __init__(self, start_time: float, period: float) -> None:
        self.start_time, self.period, self.index = start_time, period, 1

    def due(self, time: float, step_size: float) -> bool:
        """Whether a sample falls in the step ending at ``time`` (half a step's tolerance)."""
        if self.period <= 0.0:
            return True
        if time + 0.5 * step_size < self.start_time + self.index * self.period:
            return False
        while self.start_time + self.index * self.period <= time + 0.5 * step_size:
            self.index += 1
        return True


class LatencyQueue:
    """Samples waiting for their release: each (release time, sampling instant, values)."""

    def __init__(self, latency: float) -> None:
        self.latency = latency
        self.pending: deque = deque()

    def push(self, sampled_at: float, values: list[float]) -> None:
        self.pending.append((sampled_at + self.latency, sampled_at, values))

    def released(self, time: float, step_size: float) -> list[tuple[float, list[float]]]:
        """The (sampling instant, values) whose release falls at or before ``time``."""
        out = []
        while self.pending and self.pending[0][0] <= time + 0.5 * step_size:
            _, stamp, values = self.pending.popleft()
            out.append((stamp, values))
        return out

    def state(self) -> list:
        return [list(p) for p in self.pending]

    def restore(self, state: list) -> None:
        self.pending = deque((float(r), float(s), [float(v) for v in vals]) for r, s, vals in state)

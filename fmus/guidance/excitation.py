"""Excitation missions for system identification: PRBS, chirp and zig-zag references.

System identification needs inputs that excite each degree of freedom over the band of
its dynamics, at more than one speed, so that the parameters of eq 8 (added mass and
drag) and the linear damping can be told apart (Ljung, System Identification, 2nd ed.,
1999, ch. 13: persistent excitation; Smallwood and Whitcomb, IEEE J. Oceanic Eng.
28(2), 2003, fly the same kinds of input per degree of freedom).  The vehicle flies them
in closed loop: the excitation is the reference of the guidance role, and the
controller's motor commands, which a real vehicle logs, are the identification's input.
Closed loop keeps a real vehicle inside its pool and its attitude bounded; the price is
that the command is correlated with the disturbances, which the output-error fit of
subjugator.identification accounts for by simulating from the commands themselves.

Each ``channel`` drives one degree of freedom (``dof`` u v w p q r) by its *rate*: the
body velocity u v w along the start heading's axes (u forward, v to starboard, w down)
rotated with the reference heading, or the Euler-angle rate of roll, pitch or yaw.  The
reference pose is the integral of the rates; its rate and acceleration are analytic.
A channel's rate is ``offset + amplitude e(t)`` (m/s or deg/s), faded in and out over
``ramp`` seconds by the minimum-jerk shape s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5
(Flash and Hogan 1985), so that the reference, its rate and its acceleration are
continuous, as the sliding-mode controller's feed-forward (eq 20) needs.  The static
``offset`` moves the operating point away from zero speed, so that the linear and the
quadratic drag differ; it is refused on roll and pitch, whose angle it would wind up.

Signals e(t) (dimensionless, peak 1):

* ``prbs``: a maximum-length pseudo-random binary sequence (an ``order``-bit linear
  feedback shift register, Ljung 1999 section 13.3), one bit every ``bit_time`` s, each
  change of level smoothed by the minimum-jerk shape over ``smoothing`` s;
* ``chirp``: sin(2 pi (f0 t + (f1 - f0) t^2 / (2 D))), the linear sweep from ``f0`` to
  ``f1`` Hz over the channel's duration D;
* ``zigzag`` (on r and w only): the heading or depth alternates between +-amplitude
  (deg or m) about the start, each switch a minimum-jerk move of ``switch_time`` s, then
  a hold of ``hold`` s: the zig-zag manoeuvre of ship trials (Fossen 2011, Handbook of
  Marine Craft Hydrodynamics and Motion Control, section 13.3.4) in yaw and in depth.

Every excitation is checked against the thrust envelope: the motor forces that the
nominal model (eq 9 inverted, vehicle.py) needs to follow the reference must stay within
``envelope`` (default 0.7) of the motor limit, leaving the rest to the controller.
"""
from __future__ import annotations

import math

import numpy as np

from ..common.kinematics import wrap_angle
from ..common.vehicle import DOF, NOMINAL, VehicleDynamics

SIGNALS = ("prbs", "chirp", "zigzag")
CHANNEL_KEYS = {"dof", "signal", "amplitude", "offset", "bit_time", "smoothing", "order", "seed",
                "f0", "f1", "switch_time", "hold"}
MISSION_KEYS = {"channels", "duration", "ramp", "envelope"}
#: The reference's own grid for the integral of the rates (s): the trapezoid's error over it
#: is far below the controller's step.
GRID_STEP = 0.002
#: The default share of the motor limit an excitation may need.
DEFAULT_ENVELOPE = 0.7
#: Feedback taps of maximum-length LFSRs of 5 to 10 bits (Alfke, Xilinx XAPP052, 1996, table 3).
LFSR_TAPS = {5: (5, 3), 6: (6, 5), 7: (7, 6), 8: (8, 6, 5, 4), 9: (9, 5), 10: (10, 7)}
#: Peak roll or pitch of a reference (rad): beyond it an excitation is refused.
MAX_TILT = math.radians(30.0)


class ExcitationError(ValueError):
    """An excitation that cannot be flown; the text names the key and the value."""


def _shape(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The minimum-jerk s(tau), s' and s'' on [0, 1], clipped outside."""
    t = np.clip(tau, 0.0, 1.0)
    inside = (tau > 0.0) & (tau < 1.0)
    s = t ** 3 * (10.0 - 15.0 * t + 6.0 * t ** 2)
    ds = np.where(inside, 30.0 * t ** 2 * (1.0 - t) ** 2, 0.0)
    dds = np.where(inside, 60.0 * t * (1.0 - t) * (1.0 - 2.0 * t), 0.0)
    return s, ds, dds


def prbs_bits(order: int, seed: int, count: int) -> np.ndarray:
    """``count`` bits (+-1) of the maximum-length sequence of an ``order``-bit Fibonacci LFSR
    (taps LFSR_TAPS; tap t feeds back bit order - t of the right-shifting register), started
    from the non-zero state ``seed``: period 2^order - 1, one more +1 than -1 in a period."""
    taps = LFSR_TAPS[order]
    state = (seed % (2 ** order - 1)) + 1
    bits = np.empty(count)
    for k in range(count):
        bit = 0
        for tap in taps:
            bit ^= (state >> (order - tap)) & 1
        bits[k] = 1.0 if state & 1 else -1.0
        state = (state >> 1) | (bit << (order - 1))
    return bits


class Channel:
    """One degree of freedom's rate signal: offset + amplitude e(t), and its time derivative."""

    def __init__(self, spec: dict, duration: float, where: str) -> None:
        unknown = sorted(set(spec) - CHANNEL_KEYS)
        if unknown:
            raise ExcitationError(f"{where}: unknown key {unknown[0]!r}; known: {', '.join(sorted(CHANNEL_KEYS))}")
        self.dof = spec.get("dof")
        if self.dof not in DOF:
            raise ExcitationError(f"{where}.dof = {self.dof!r}: expected one of {', '.join(DOF)}")
        self.signal = spec.get("signal")
        if self.signal not in SIGNALS:
            raise ExcitationError(f"{where}.signal = {self.signal!r}: expected one of {', '.join(SIGNALS)}")
        angular = self.dof in "pqr"
        scale = math.radians(1.0) if angular else 1.0          # deg and deg/s inside: rad
        self.amplitude = _positive(spec.get("amplitude"), f"{where}.amplitude") * scale
        self.offset = _finite(spec.get("offset", 0.0), f"{where}.offset") * scale
        if self.offset != 0.0 and self.dof in "pq":
            raise ExcitationError(f"{where}.offset = {spec['offset']!r}: a static offset in {self.dof} would "
                                  "wind the roll or pitch up; only u, v, w and r take one")
        self.duration = duration
        if self.signal == "prbs":
            self.bit_time = _positive(spec.get("bit_time", 2.0), f"{where}.bit_time")
            self.smoothing = _positive(spec.get("smoothing", 0.3 * self.bit_time), f"{where}.smoothing")
            if self.smoothing > self.bit_time:
                raise ExcitationError(f"{where}.smoothing = {self.smoothing!r}: must not exceed bit_time")
            order = spec.get("order", 7)
            if order not in LFSR_TAPS:
                raise ExcitationError(f"{where}.order = {order!r}: expected one of {sorted(LFSR_TAPS)}")
            count = int(math.ceil(duration / self.bit_time)) + 2
            self.bits = prbs_bits(order, int(spec.get("seed", 1)), count)
        elif self.signal == "chirp":
            self.f0 = _positive(spec.get("f0", 0.02), f"{where}.f0")
            self.f1 = _positive(spec.get("f1", 0.5), f"{where}.f1")
        else:
            if self.dof not in "rw":
                raise ExcitationError(f"{where}: a zigzag is flown in yaw (r) or depth (w), not {self.dof}")
            self.switch_time = _positive(spec.get("switch_time", 6.0), f"{where}.switch_time")
            self.hold = _finite(spec.get("hold", 6.0), f"{where}.hold")

    def rate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """e-part of the rate (offset excluded) and its time derivative at times ``t``."""
        if self.signal == "prbs":
            k = np.clip(np.floor(t / self.bit_time).astype(int), 0, len(self.bits) - 1)
            previous = np.where(k > 0, self.bits[np.maximum(k - 1, 0)], 0.0)
            s, ds, _ = _shape((t - k * self.bit_time) / self.smoothing)
            jump = self.bits[k] - previous
            return self.amplitude * (previous + jump * s), self.amplitude * jump * ds / self.smoothing
        if self.signal == "chirp":
            sweep = (self.f1 - self.f0) / self.duration
            phase = 2.0 * math.pi * (self.f0 * t + 0.5 * sweep * t ** 2)
            frequency = 2.0 * math.pi * (self.f0 + sweep * t)
            return self.amplitude * np.sin(phase), self.amplitude * np.cos(phase) * frequency
        # zigzag: level +-A; the first move from 0 to +A, then 2A moves
        period = self.switch_time + self.hold
        k = np.floor(t / period).astype(int)
        _, ds, dds = _shape((t - k * period) / self.switch_time)
        size = np.where(k == 0, 1.0, 2.0) * np.where(k % 2 == 0, 1.0, -1.0) * self.amplitude
        return size * ds / self.switch_time, size * dds / self.switch_time ** 2


class Excitation:
    """The reference of an excitation mission; :meth:`reference` as mission_trajectory.Mission's."""

    def __init__(self, name: str, start: np.ndarray, data: dict) -> None:
        self.name = name
        self.start = start
        self.duration = _positive(data.get("duration"), "duration")
        self.ramp = _finite(data.get("ramp", 5.0), "ramp")
        if not 0.0 <= 2.0 * self.ramp <= self.duration:
            raise ExcitationError(f"ramp = {self.ramp!r}: must be >= 0 s and at most half the duration")
        self.envelope = _finite(data.get("envelope", DEFAULT_ENVELOPE), "envelope")
        channels = data.get("channels")
        if not isinstance(channels, list) or not channels:
            raise ExcitationError(f"channels = {channels!r}: expected a non-empty list of channels")
        self.channels = []
        for i, spec in enumerate(channels):
            if not isinstance(spec, dict):
                raise ExcitationError(f"channels[{i}] = {spec!r}: expected a JSON object")
            self.channels.append(Channel(spec, self.duration, f"channels[{i}]"))
        dofs = [c.dof for c in self.channels]
        if len(set(dofs)) != len(dofs):
            raise ExcitationError(f"channels: one channel a degree of freedom, got {', '.join(dofs)}")
        self.end_time = self.duration
        self._grid = np.arange(0.0, self.duration + 2 * GRID_STEP, GRID_STEP)
        self._rates, self._accelerations, self._poses = self._integrate(self._grid)
        self._check()

    def body_rates(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The six rates (u v w along the start axes, roll pitch yaw rates) and their
        derivatives at times ``t``, faded in and out over the ramp."""
        t = np.clip(np.asarray(t, float), 0.0, self.duration)
        if self.ramp > 0.0:
            up, dup, _ = _shape(t / self.ramp)
            down, ddown, _ = _shape((self.duration - t) / self.ramp)
            fade, dfade = up * down, dup / self.ramp * down - up * ddown / self.ramp
        else:
            fade, dfade = np.ones_like(t), np.zeros_like(t)
        rates, derivatives = np.zeros((6, t.size)), np.zeros((6, t.size))
        for c in self.channels:
            e, de = c.rate(t)
            row = DOF.index(c.dof)
            if c.signal == "zigzag":         # a level manoeuvre: not faded, it starts and ends at rest
                rates[row], derivatives[row] = e, de
            else:
                rates[row] = fade * (c.offset + e)
                derivatives[row] = dfade * (c.offset + e) + fade * de
        return rates, derivatives

    def _integrate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """NED rates, accelerations and the pose (trapezoidal integral) on the grid."""
        body, body_dot = self.body_rates(t)
        angles = np.zeros((3, t.size))
        for row in range(3):
            angles[row] = np.concatenate([[0.0], np.cumsum(0.5 * (body[3 + row, 1:] + body[3 + row, :-1])
                                                           * np.diff(t))])
        psi = self.start[3] + angles[2]
        c, s = np.cos(psi), np.sin(psi)
        rates = np.array([c * body[0] - s * body[1], s * body[0] + c * body[1], body[2],
                          body[3], body[4], body[5]])
        psi_dot = body[5]
        accelerations = np.array([c * body_dot[0] - s * body_dot[1] - psi_dot * (s * body[0] + c * body[1]),
                                  s * body_dot[0] + c * body_dot[1] + psi_dot * (c * body[0] - s * body[1]),
                                  body_dot[2], body_dot[3], body_dot[4], body_dot[5]])
        poses = np.zeros((6, t.size))
        for row in range(3):
            poses[row] = self.start[row] + np.concatenate(
                [[0.0], np.cumsum(0.5 * (rates[row, 1:] + rates[row, :-1]) * np.diff(t))])
        poses[3], poses[4], poses[5] = angles[0], angles[1], psi
        return rates, accelerations, poses

    def _check(self) -> None:
        """Refuse a reference that leaves the water, tilts too far or needs more thrust than
        the envelope: eq 9 inverted with the nominal model, tau = M a + d |nu| nu (body frame)."""
        if np.min(self._poses[2]) < 0.0:
            raise ExcitationError(f"the reference reaches depth {np.min(self._poses[2]):.2f} m: above the "
                                  "surface (start deeper, or lower the w offset or amplitude)")
        tilt = np.max(np.abs(self._poses[3:5]))
        if tilt > MAX_TILT:
            raise ExcitationError(f"the reference tilts {math.degrees(tilt):.1f} deg in roll or pitch: more than "
                                  f"{math.degrees(MAX_TILT):.0f} deg (lower the p or q amplitude)")
        body, body_dot = self.body_rates(self._grid)
        dynamics = VehicleDynamics(NOMINAL)
        tau = dynamics.mass_diagonal[:, None] * body_dot + dynamics.drag[:, None] * np.abs(body) * body
        forces = dynamics.allocation_inverse @ tau
        peak = float(np.max(np.abs(forces)))
        if peak > self.envelope * NOMINAL.thrust_max:
            raise ExcitationError(f"the excitation needs {peak:.0f} N on a motor by the nominal model: more than "
                                  f"envelope = {self.envelope:g} of the {NOMINAL.thrust_max:g} N limit (lower an "
                                  "amplitude or offset, or slow the signal)")

    def reference(self, time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose, rate and acceleration (NED, as Mission.reference) at ``time`` s; after the end
        the last pose is held."""
        if time <= 0.0:
            pose = np.array([*self.start[:3], 0.0, 0.0, wrap_angle(self.start[3])])
            return pose, np.zeros(6), np.zeros(6)
        t = min(time, self.duration)
        k = min(int(t / GRID_STEP), self._grid.size - 2)
        rate_now = np.array([np.interp(t, self._grid, r) for r in self._rates])
        pose = self._poses[:, k] + 0.5 * (self._rates[:, k] + rate_now) * (t - self._grid[k])
        pose[5] = wrap_angle(pose[5])
        if time >= self.duration:
            return pose, np.zeros(6), np.zeros(6)
        acceleration = np.array([np.interp(t, self._grid, a) for a in self._accelerations])
        return pose, rate_now, acceleration


def _finite(value: object, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ExcitationError(f"{where} = {value!r}: expected a finite number")
    return float(value)


def _positive(value: object, where: str) -> float:
    number = _finite(value, where)
    if number <= 0.0:
        raise ExcitationError(f"{where} = {value!r}: must be > 0")
    return number

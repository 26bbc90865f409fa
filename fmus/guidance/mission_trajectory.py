"""The reference of a mission: minimum-jerk segments through waypoints, free of FMI.

A mission (mission.py reads one) is one list of waypoints, NED positions with an
optional heading, speed and hold time, and the list a chain of segments from one
pose (x, y, z, psi) to the next.  Each segment is the quintic rest-to-rest
polynomial

    p(t) = p0 + (p1 - p0) s(tau),  s = 10 tau^3 - 15 tau^4 + 6 tau^5,  tau = (t - t0) / T,

the minimum-jerk profile (Flash and Hogan 1985, J. Neurosci. 5(7)): s(0) = 0,
s(1) = 1 and s', s'' zero at both ends, so the reference, its rate and its
acceleration are continuous everywhere (at the junctions all three rates are
zero), which is what the sliding-mode controller's feed-forward needs (eq 20 uses
the desired acceleration).  Only the jerk jumps, at the junctions.  All the
axes of a segment share its s, so the vehicle moves on the straight line between
waypoints.  The duration T is the shortest that keeps the profile's peaks,
speed 15/8 d / T and acceleration 10/sqrt(3) d / T^2 (d the distance, or the
heading change), within the mission's limits.  (Fossen 2011, Handbook of
Marine Craft Hydrodynamics and Motion Control, section 10.2.1, makes the same
kind of reference with a third-order filter of a piecewise-constant set point;
the polynomial has the same continuity with a known end time.)

The reference stops at every waypoint; it is a trajectory for a fully actuated
vehicle, not a path-following law.  Without a heading, the vehicle first turns
on the spot to face the next waypoint (when it is more than TURN_DISTANCE_M
away horizontally), then moves; with one, it turns while it moves.  After the
last waypoint it holds the last pose for ever (station keeping).
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from ..common.kinematics import wrap_angle

#: Peak speed and acceleration of the minimum-jerk profile, per unit distance and
#: duration: v_max = 15/8 d / T, a_max = 10/sqrt(3) d / T^2.
PEAK_SPEED = 15.0 / 8.0
PEAK_ACCELERATION = 10.0 / math.sqrt(3.0)
#: Without a heading, a waypoint further than this horizontally is faced before moving (m).
TURN_DISTANCE_M = 0.1


@dataclass(frozen=True)
class Waypoint:
    """A point the reference stops at, NED (m), and how it gets there."""

    x: float
    y: float
    z: float
    heading: float | None     # rad, None: face the way to go
    speed: float              # m/s, peak speed of the segment that ends here
    hold: float               # s


@dataclass(frozen=True)
class Segment:
    """One rest-to-rest quintic from ``start`` to ``end`` (x, y, z, psi unwrapped)."""

    start_time: float
    duration: float
    start: np.ndarray
    end: np.ndarray


class Mission:
    """A chain of segments; :meth:`reference` evaluates it at any time."""

    def __init__(self, name: str, start: np.ndarray, segments: list[Segment]) -> None:
        self.name = name
        self.segments = segments
        self.start = start
        self.final = segments[-1].end if segments else start
        self.end_time = segments[-1].start_time + segments[-1].duration if segments else 0.0
        self._starts = [s.start_time for s in segments]

    def reference(self, time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose, rate and acceleration (NED world frame, as circle_reference) at ``time``
        (s from the mission's start): roll and pitch zero, heading wrapped to [-pi, pi)."""
        position, rate, acceleration = self._evaluate(time)
        pose = np.array([position[0], position[1], position[2], 0.0, 0.0, wrap_angle(position[3])])
        return (pose, np.array([rate[0], rate[1], rate[2], 0.0, 0.0, rate[3]]),
                np.array([acceleration[0], acceleration[1], acceleration[2], 0.0, 0.0, acceleration[3]]))

    def _evaluate(self, time: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        zero = np.zeros(4)
        if not self.segments or time <= 0.0:
            return (self.start.copy(), zero, zero.copy())
        index = bisect.bisect_right(self._starts, time) - 1
        segment = self.segments[index]
        elapsed = time - segment.start_time
        if elapsed >= segment.duration:
            return (segment.end.copy(), zero, zero.copy())
        tau = elapsed / segment.duration
        shape = tau ** 3 * (10.0 - 15.0 * tau + 6.0 * tau ** 2)
        speed = 30.0 * tau ** 2 * (1.0 - tau) ** 2 / segment.duration
        accel = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / segment.duration ** 2
        delta = segment.end - segment.start
        return segment.start + delta * shape, delta * speed, delta * accel


def _duration(distance: float, turn: float, speed: float, limits: dict[str, float]) -> float:
    """The shortest quintic that keeps speed, acceleration, yaw rate and yaw
    acceleration within their limits."""
    yaw_rate = math.radians(limits["yaw_rate_deg"])
    yaw_acceleration = math.radians(limits["yaw_acceleration_deg"])
    return max(PEAK_SPEED * distance / speed, math.sqrt(PEAK_ACCELERATION * distance / limits["acceleration"]),
               PEAK_SPEED * turn / yaw_rate, math.sqrt(PEAK_ACCELERATION * turn / yaw_acceleration))


def trajectory(name: str, start: np.ndarray, points: list[Waypoint], limits: dict[str, float]) -> Mission:
    """The chain of segments from ``start`` (x, y, z, psi) through ``points`` (module
    docstring), each within ``limits`` (mission.LIMITS' keys)."""
    segments: list[Segment] = []
    pose = start.copy()
    clock = 0.0

    def add(target: np.ndarray, duration: float) -> None:
        nonlocal pose, clock
        if duration > 0.0:
            segments.append(Segment(clock, duration, pose.copy(), target.copy()))
            clock += duration
        pose = target.copy()

    for waypoint in points:
        target = np.array([waypoint.x, waypoint.y, waypoint.z, pose[3]])
        dx, dy = waypoint.x - pose[0], waypoint.y - pose[1]
        if waypoint.heading is None:
            if math.hypot(dx, dy) > TURN_DISTANCE_M:            # face the way to go, on the spot
                facing = pose.copy()
                facing[3] = pose[3] + wrap_angle(math.atan2(dy, dx) - pose[3])
                add(facing, _duration(0.0, abs(facing[3] - pose[3]), waypoint.speed, limits))
                target[3] = pose[3]
        else:
            target[3] = pose[3] + wrap_angle(waypoint.heading - pose[3])
        distance = float(np.linalg.norm(target[:3] - pose[:3]))
        add(target, _duration(distance, abs(target[3] - pose[3]), waypoint.speed, limits))
        if waypoint.hold > 0.0:
            add(pose.copy(), waypoint.hold)
    return Mission(name, start, segments)

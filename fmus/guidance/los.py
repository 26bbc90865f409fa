"""Line-of-sight path following, plain and integral, free of FMI.

The path is a mission's waypoints (mission.py ``waypoints_of``: waypoints, lawnmower,
the same JSON the mission guidance flies), flown as straight segments P_k -> P_k+1.
On segment k with path-tangential angle pi_p = atan2(dy, dx), the vehicle's along-
and cross-track errors are (Fossen 2021, Handbook of Marine Craft Hydrodynamics and
Motion Control, 2nd ed., ch. 12, path following for straight lines):

    [x_e, y_e] = R(pi_p)' (p - P_k)                     (y_e > 0: to starboard of the path)

and the lookahead-based LOS law gives the desired course

    chi_d = pi_p - atan((y_e + sigma y_int) / Delta)

with the lookahead distance Delta (m).  sigma = 0 is plain LOS; sigma > 0 is integral
LOS (ILOS; Borhaug, Pavlov and Pettersen 2008, Integral LOS control for path following
of underactuated marine surface vessels in the presence of constant ocean currents,
47th IEEE CDC; Fossen 2021, ch. 12), with

    d y_int / dt = U Delta y_e / (Delta^2 + (y_e + sigma y_int)^2)

(the speed U makes y_int a length; the denominator slows the integral far from the
path, which limits its windup).  A constant cross drift v_c (a current the control
does not cancel) leaves plain LOS at y_e = Delta tan(asin(v_c / U)); ILOS rests at y_e
= 0 with the course turned into the drift by atan(sigma y_int / Delta): the crab angle.

The reference for the pose-tracking controllers (docs/interfaces.md: pose, rate and
acceleration): the vehicle's own horizontal position as the desired one, so the
horizontal error is zero and the controller tracks the desired velocity U along chi_d;
the heading chi_d, so that the vehicle faces its course (crabbing by the integral);
the depth interpolated along the segment.  A segment shorter horizontally than
``acceptance`` (the dive to the first waypoint of a survey) is flown as a pose to
reach (its cross-track error the horizontal distance from the vertical line); the next
segment starts when the vehicle is within ``acceptance`` of its end along the track.  After the last waypoint the reference holds it (station keeping).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..common.kinematics import wrap_angle
from .mission_trajectory import Waypoint

#: Defaults: the lookahead, 2 m (about twice the hull's length: short enough to
#: converge within a 2 m survey lane spacing, long enough not to overshoot at 0.4 m/s);
#: the integral gain sigma, 0 (plain LOS); the acceptance distance, 0.5 m.
LOOKAHEAD = 2.0
INTEGRAL_GAIN = 0.0
ACCEPTANCE = 0.5


@dataclass(frozen=True)
class LosGains:
    lookahead: float = LOOKAHEAD       # Delta, m (> 0)
    integral_gain: float = INTEGRAL_GAIN   # sigma, 1 (0 = plain LOS)
    acceptance: float = ACCEPTANCE     # m
    speed: float = 0.4                 # U, m/s
    acceleration: float = 0.1          # the ramp of U from rest, m/s^2


class LineOfSight:
    """The LOS (or ILOS) guidance along a list of waypoints, stepped in time."""

    def __init__(self, start: np.ndarray, waypoints: list[Waypoint], gains: LosGains) -> None:
        self.points = [np.array([start[0], start[1], start[2]])] + [np.array([w.x, w.y, w.z]) for w in waypoints]
        self.gains = gains
        self.segment = 0                # the segment flown: points[segment] -> points[segment + 1]
        self.integral = 0.0             # y_int, m
        self.cross_track = 0.0          # y_e, m
        self.time = 0.0
        self.heading = float(start[3])  # the last commanded heading (held where a segment gives none)

    @property
    def finished(self) -> bool:
        return self.segment >= len(self.points) - 1

    def _errors(self, position: np.ndarray) -> tuple[float, float, float, float]:
        """(pi_p, length, x_e, y_e) of the current segment."""
        a, b = self.points[self.segment], self.points[self.segment + 1]
        dx, dy = b[0] - a[0], b[1] - a[1]
        angle, length = math.atan2(dy, dx), math.hypot(dx, dy)
        ex, ey = position[0] - a[0], position[1] - a[1]
        along = math.cos(angle) * ex + math.sin(angle) * ey
        cross = -math.sin(angle) * ex + math.cos(angle) * ey
        return angle, length, along, cross

    def _advance_segment(self, position: np.ndarray) -> None:
        """Move to the next segment while the vehicle is within the acceptance of the current end."""
        while not self.finished:
            _, length, along, _ = self._errors(position)
            end = self.points[self.segment + 1]
            if length < self.gains.acceptance:
                reached = float(np.linalg.norm(position - end)) < self.gains.acceptance
            else:
                reached = along >= length - self.gains.acceptance
            if not reached:
                return
            self.segment += 1
            self.integral = 0.0

    def reference(self, position: np.ndarray, step_size: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The reference (pose, rate, acceleration) for the vehicle at ``position`` (x, y, z,
        m, NED), then the integral advanced over ``step_size`` s (explicit Euler)."""
        position = np.asarray(position, float)
        self._advance_segment(position)
        zero = np.zeros(6)
        if self.finished:
            end = self.points[-1]
            self.cross_track = 0.0
            return np.array([end[0], end[1], end[2], 0.0, 0.0, self.heading]), zero, zero
        angle, length, along, cross = self._errors(position)
        a, b = self.points[self.segment], self.points[self.segment + 1]
        if length < self.gains.acceptance:            # a dive (or a short hop): a pose to reach
            self.cross_track = math.hypot(position[0] - b[0], position[1] - b[1])   # off the vertical line
            return np.array([b[0], b[1], b[2], 0.0, 0.0, self.heading]), zero, zero
        g = self.gains
        effective = cross + g.integral_gain * self.integral
        course = wrap_angle(angle - math.atan(effective / g.lookahead))        # chi_d
        speed = min(g.speed, g.acceleration * self.time) if g.acceleration > 0.0 else g.speed
        share = min(max(along / length, 0.0), 1.0)
        depth = a[2] + (b[2] - a[2]) * share
        depth_rate = (b[2] - a[2]) / length * speed if 0.0 < share < 1.0 else 0.0
        pose = np.array([position[0], position[1], depth, 0.0, 0.0, course])
        rate = np.array([speed * math.cos(course), speed * math.sin(course), depth_rate, 0.0, 0.0, 0.0])
        self.cross_track = cross
        self.heading = course
        if g.integral_gain > 0.0:
            self.integral += step_size * speed * g.lookahead * cross / (g.lookahead ** 2 + effective ** 2)
        self.time += step_size
        return pose, rate, zero

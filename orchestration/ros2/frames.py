"""The toolkit's frames as ROS expects them: NED world and FRD body inside, ENU world and
FLU body at the ROS boundary (REP 103, Standard Units of Measure and Coordinate
Conventions; REP 105, Coordinate Frames for Mobile Platforms).

Everything inside the toolkit is in the paper's frames (its eqs 1-4: x north, y east,
z down; body x forward, y starboard, z down).  ROS tools (rviz, Foxglove's 3-D panel,
robot_localization) assume x east, y north, z up, and body x forward, y left, z up.
Every value that leaves the toolkit towards ROS goes through this module, and every
value that comes back (a ROS controller's wrench) goes through it the other way:

* a world vector (position, NED velocity) (n, e, d) is (e, n, -d) in ENU;
* a body vector (velocity, rate, force, moment) (x, y, z) is (x, -y, -z) in FLU;
* the attitude q_ENU_FLU = q_ENU_NED * q_NED_FRD * q_FRD_FLU, where q_NED_FRD is the
  paper's z-y-x Euler rotation (eq 4), q_ENU_NED the half turn about (1, 1, 0)/sqrt 2
  and q_FRD_FLU the half turn about x (Diebel 2006, Representing Attitude: Euler
  Angles, Unit Quaternions, and Rotation Vectors, eqs 125 and 290 for the product).

The mappings are their own inverses (each is a half turn), so the same functions map back.
Quaternions are (x, y, z, w), the order of geometry_msgs/Quaternion.
"""
from __future__ import annotations

import math

import numpy as np

_HALF = math.sqrt(0.5)
#: q_ENU_NED, (x, y, z, w): the half turn about (1, 1, 0)/sqrt 2 that swaps north and east
#: and turns down into up.
ENU_FROM_NED = np.array([_HALF, _HALF, 0.0, 0.0])
#: q_FRD_FLU, (x, y, z, w): the half turn about the body x axis.
FRD_FROM_FLU = np.array([1.0, 0.0, 0.0, 0.0])


def world_to_enu(north: np.ndarray, east: np.ndarray, down: np.ndarray) -> np.ndarray:
    """NED world vectors as ENU, n x 3 (its own inverse: ENU in, NED out)."""
    return np.column_stack([east, north, -np.asarray(down, float)])


def body_to_flu(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """FRD body vectors as FLU, n x 3 (its own inverse: FLU in, FRD out)."""
    return np.column_stack([x, -np.asarray(y, float), -np.asarray(z, float)])


def euler_to_quaternion(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """q_NED_FRD, n x 4 (x, y, z, w), of the z-y-x Euler angles of the paper's eq 4
    (Diebel 2006, eq 290)."""
    cr, sr = np.cos(np.asarray(roll, float) / 2), np.sin(np.asarray(roll, float) / 2)
    cp, sp = np.cos(np.asarray(pitch, float) / 2), np.sin(np.asarray(pitch, float) / 2)
    cy, sy = np.cos(np.asarray(yaw, float) / 2), np.sin(np.asarray(yaw, float) / 2)
    return np.column_stack([sr * cp * cy - cr * sp * sy,
                            cr * sp * cy + sr * cp * sy,
                            cr * cp * sy - sr * sp * cy,
                            cr * cp * cy + sr * sp * sy])


def quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a * b for rows of (x, y, z, w) quaternions (Hamilton product; Diebel 2006, eq 125)."""
    a, b = np.atleast_2d(a), np.atleast_2d(b)
    ax, ay, az, aw = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    bx, by, bz, bw = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    return np.column_stack([aw * bx + ax * bw + ay * bz - az * by,
                            aw * by - ax * bz + ay * bw + az * bx,
                            aw * bz + ax * by - ay * bx + az * bw,
                            aw * bw - ax * bx - ay * by - az * bz])


def attitude_to_enu_flu(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """q_ENU_FLU, n x 4 (x, y, z, w), of the paper's NED/FRD Euler angles, w >= 0."""
    q = quaternion_product(quaternion_product(ENU_FROM_NED, euler_to_quaternion(roll, pitch, yaw)),
                           FRD_FROM_FLU)
    return np.where(q[:, 3:4] < 0.0, -q, q)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of one unit quaternion (x, y, z, w) (Diebel 2006, eq 125)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])

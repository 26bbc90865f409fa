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
Quaternions are (x, y, z, w), the order of geometry_msgs/Quaternion.  Every function takes
and returns its components one by one, each a float or a numpy array of one value per
row: the DDS link converts one step's message with floats (a few microseconds), a log a
whole run's rows with arrays.
"""
from __future__ import annotations

import math

import numpy as np

_HALF = math.sqrt(0.5)
#: q_ENU_NED, (x, y, z, w): the half turn about (1, 1, 0)/sqrt 2 that swaps north and east
#: and turns down into up.
ENU_FROM_NED = (_HALF, _HALF, 0.0, 0.0)
#: q_FRD_FLU, (x, y, z, w): the half turn about the body x axis.
FRD_FROM_FLU = (1.0, 0.0, 0.0, 0.0)


def world_to_enu(north, east, down) -> tuple:
    """An NED world vector as ENU (its own inverse: ENU in, NED out)."""
    return east, north, -down


def body_to_flu(x, y, z) -> tuple:
    """An FRD body vector as FLU (its own inverse: FLU in, FRD out)."""
    return x, -y, -z


def euler_rates_to_enu_flu(roll_rate, pitch_rate, yaw_rate) -> tuple:
    """Time derivatives (any order) of the NED/FRD Euler angles as those of the ENU/FLU
    z-y-x Euler angles of the same attitude (their own inverse): the ENU/FLU angles are
    (roll, -pitch, pi/2 - yaw), as the quaternions below give."""
    return roll_rate, -pitch_rate, -yaw_rate


def euler_to_quaternion(roll, pitch, yaw) -> tuple:
    """q_NED_FRD (x, y, z, w) of the z-y-x Euler angles of the paper's eq 4 (Diebel 2006, eq 290)."""
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return (sr * cp * cy - cr * sp * sy, cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy, cr * cp * cy + sr * sp * sy)


def quaternion_product(a: tuple, b: tuple) -> tuple:
    """a * b of (x, y, z, w) quaternions (Hamilton product; Diebel 2006, eq 125)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def attitude_to_enu_flu(roll, pitch, yaw) -> tuple:
    """q_ENU_FLU (x, y, z, w), w >= 0, of the paper's NED/FRD Euler angles."""
    q = quaternion_product(quaternion_product(ENU_FROM_NED, euler_to_quaternion(roll, pitch, yaw)), FRD_FROM_FLU)
    sign = np.where(q[3] < 0.0, -1.0, 1.0)
    return tuple(sign * c for c in q)


def quaternion_to_euler(q: tuple) -> tuple:
    """The z-y-x Euler angles (roll, pitch, yaw) of a unit quaternion (x, y, z, w)
    (Diebel 2006, eq 290 solved for the angles; pitch clipped to +-pi/2)."""
    x, y, z, w = q
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def attitude_from_enu_flu(q: tuple) -> tuple:
    """The paper's NED/FRD Euler angles (roll, pitch, yaw) of q_ENU_FLU:
    q_NED_FRD = q_NED_ENU * q_ENU_FLU * q_FLU_FRD, each half turn its own inverse."""
    return quaternion_to_euler(quaternion_product(quaternion_product(ENU_FROM_NED, q), FRD_FROM_FLU))


def quaternion_to_matrix(q) -> np.ndarray:
    """The rotation matrix of one unit quaternion (x, y, z, w) (Diebel 2006, eq 125)."""
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])

"""The ROS 2 topics a run is published on: names, message types, frames and QoS, one
table for the MCAP log, the live view and docs/ros2.md.

Each topic needs some recorded signals; a run that lacks them (no estimator, or a
--record that leaves them out) has no such topic.
"""
from __future__ import annotations

from dataclasses import dataclass

#: REP 105's names: the world frame (ENU, fixed at the path's origin) and the vehicle's
#: body frame (FLU); the estimate's body frame is a second child of the world.
WORLD_FRAME = "map"
BODY_FRAME = "base_link"
ESTIMATE_BODY_FRAME = "base_link_estimate"
MOTORS = ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")
POSE = ("x", "y", "z", "roll", "pitch", "yaw")
VELOCITY = ("u", "v", "w", "p", "q", "r")


@dataclass(frozen=True)
class Topic:
    """One published topic and the signals it is made of."""

    name: str
    msgtype: str
    needs: tuple[str, ...]       # recorded signals the topic needs
    rate: str                    # "output": at the output interval; "once"; else the sample counter
    meaning: str
    latched: bool = False        # transient-local durability, depth 1 (the reference path)


def _signals(component: str, names: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(f"{component}.{name}" for name in names)


TOPICS: tuple[Topic, ...] = (
    Topic("/truth/odometry", "nav_msgs/msg/Odometry", _signals("plant", POSE + VELOCITY), "output",
          "true pose (map, ENU) and body velocity (base_link, FLU); covariance zero"),
    Topic("/estimate/odometry", "nav_msgs/msg/Odometry",
          _signals("estimator", POSE + VELOCITY) + _signals("estimator", tuple(f"P_{n}" for n in POSE + VELOCITY)),
          "output", "EKF estimate, covariance diagonal from P (its off-diagonal terms are not outputs)"),
    Topic("/tf", "tf2_msgs/msg/TFMessage", _signals("plant", POSE), "output",
          "map -> base_link (truth), and map -> base_link_estimate when there is an estimate"),
    Topic("/controller/wrench", "geometry_msgs/msg/WrenchStamped", _signals("controller", MOTORS), "output",
          "commanded body force and moment B f (eq 14), base_link, FLU"),
    Topic("/controller/thrusts", "std_msgs/msg/Float64MultiArray", _signals("controller", MOTORS), "output",
          "commanded motor forces, N, in the order f_xL f_xR f_yT f_yB f_zF f_zB (eq 15)"),
    Topic("/reference/pose", "geometry_msgs/msg/PoseStamped", _signals("guidance", tuple(f"{n}_d" for n in POSE)),
          "output", "guidance's desired pose, map, ENU"),
    Topic("/reference/path", "nav_msgs/msg/Path", _signals("guidance", tuple(f"{n}_d" for n in POSE)), "once",
          "the whole desired path at the output interval, published once at the start", latched=True),
    Topic("/tracking/error", "geometry_msgs/msg/Vector3Stamped",
          _signals("plant", ("x", "y", "z")) + _signals("guidance", ("x_d", "y_d", "z_d")), "output",
          "true position minus desired position, map, ENU, m"),
    Topic("/imu", "sensor_msgs/msg/Imu",
          _signals("plant", ("p_meas", "q_meas", "r_meas", "roll_meas", "pitch_meas", "yaw_meas", "count_gyro")),
          "plant.count_gyro", "gyro rates (FLU) and tilt and compass attitude (ENU/FLU) at each gyro sample; "
          "no accelerometer (linear_acceleration_covariance[0] = -1)"),
    Topic("/depth", "geometry_msgs/msg/PointStamped", _signals("plant", ("z_meas", "count_depth")),
          "plant.count_depth", "measured depth as map z (ENU up: z = -depth) at each depth sample; "
          "x and y are NaN (not measured)"),
    Topic("/dvl", "geometry_msgs/msg/Vector3Stamped", _signals("plant", ("dvl_u", "dvl_v", "dvl_w", "dvl_valid",
                                                                     "count_dvl")),
          "plant.count_dvl", "DVL velocity over ground, base_link, FLU, at each ping with bottom lock"),
)


def topics_for(columns: list[str] | tuple[str, ...]) -> list[Topic]:
    """The topics whose signals ``columns`` all hold."""
    present = set(columns)
    return [topic for topic in TOPICS if present.issuperset(topic.needs)]

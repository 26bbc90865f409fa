"""The controller's request and reply as ROS 2 messages over DDS (docs/ros2.md): the
topics, their QoS, and the 30 inputs and 6 motor forces of the HIL protocol's order
(hil_protocol.py) converted to ENU/FLU messages and back (ros_frames.py).

Each step the simulation publishes two messages stamped with the step's time t_k:

* ``rt/subjugator/controller/state``, nav_msgs/Odometry: the fed-back state, pose in
  ``map`` (ENU), velocity in ``base_link`` (FLU);
* ``rt/subjugator/controller/reference``, trajectory_msgs/MultiDOFJointTrajectory with
  one point: the desired pose (``transforms``), its rate (``velocities``) and its second
  derivative (``accelerations``); linear parts in ENU, the angular parts the first and
  second time derivatives of the ENU/FLU z-y-x Euler angles (roll, -pitch, pi/2 - yaw),
  as the HIL protocol's are of the NED/FRD ones: Euler-angle rates, not angular velocity.

The controller node answers on ``rt/subjugator/controller/thrusts``, sensor_msgs/JointState:
the six motor names of eq 15 in order, their forces (N) in ``effort``, and the stamp of
the request it answers, copied exactly; the stamp matches the reply to its request.
"""
from __future__ import annotations

import math

from . import ros_frames as frames
from .hil_protocol import ProtocolError
from .vehicle import MOTOR_NAMES

#: ROS 2 topic names and their DDS names (ROS 2 prefixes topics with "rt/").
STATE_TOPIC = "/subjugator/controller/state"
REFERENCE_TOPIC = "/subjugator/controller/reference"
THRUSTS_TOPIC = "/subjugator/controller/thrusts"
DDS_PREFIX = "rt"
WORLD_FRAME, BODY_FRAME = "map", "base_link"
#: ROS 2's default QoS, which a node's create_publisher(..., 10) and create_subscription(..., 10)
#: get: reliable, volatile, keep last 10.
QOS_DEPTH = 10
#: A Cyclone DDS configuration that keeps the traffic on the loopback interface, with
#: unicast discovery (the loopback has no multicast): the tests' and a one-machine set-up's
#: (docs/ros2.md), given as CYCLONEDDS_URI to both sides.
LOOPBACK_CONFIG = ("<CycloneDDS><Domain><General><Interfaces><NetworkInterface address=\"127.0.0.1\"/>"
                   "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
                   "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>30</MaxAutoParticipantIndex>"
                   "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>")


def dds_name(topic: str) -> str:
    """A ROS 2 topic's DDS topic name: rt/subjugator/controller/state."""
    return DDS_PREFIX + topic


def default_qos():
    """Reliable, volatile, keep last 10: ROS 2's default (rmw_qos_profile_default)."""
    from cyclonedds.core import Policy, Qos
    from cyclonedds.util import duration
    return Qos(Policy.Reliability.Reliable(duration(milliseconds=100)), Policy.Durability.Volatile,
               Policy.History.KeepLast(QOS_DEPTH))


def stamp_ns(time_s: float) -> int:
    """A simulated time as the integer nanoseconds of a header stamp."""
    return int(round(time_s * 1e9))


def to_stamp(t_ns: int):
    from .ros2_types import Time
    sec, nanosec = divmod(int(t_ns), 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def from_stamp(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _vector(values):
    from .ros2_types import Vector3
    x, y, z = values
    return Vector3(float(x), float(y), float(z))


def _quaternion(q):
    from .ros2_types import Quaternion
    x, y, z, w = q
    return Quaternion(float(x), float(y), float(z), float(w))


def request_messages(t_ns: int, values) -> tuple[object, object]:
    """(state Odometry, reference MultiDOFJointTrajectory) of the 30 request values in the
    HIL protocol's order (NED/FRD), stamped ``t_ns``."""
    from .ros2_types import (Duration, Header, MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint,
                             Odometry, Point, Pose, PoseWithCovariance, Transform, Twist,
                             TwistWithCovariance)
    v = [float(x) for x in values]
    pose_d, rate_d, acceleration_d, velocity, pose = v[0:6], v[6:12], v[12:18], v[18:24], v[24:30]
    header = Header(stamp=to_stamp(t_ns), frame_id=WORLD_FRAME)
    zero = [0.0] * 36
    state = Odometry(
        header=header, child_frame_id=BODY_FRAME,
        pose=PoseWithCovariance(pose=Pose(position=Point(*frames.world_to_enu(*pose[:3])),
                                          orientation=_quaternion(frames.attitude_to_enu_flu(*pose[3:]))),
                                covariance=zero),
        twist=TwistWithCovariance(twist=Twist(linear=_vector(frames.body_to_flu(*velocity[:3])),
                                              angular=_vector(frames.body_to_flu(*velocity[3:]))),
                                  covariance=zero))
    point = MultiDOFJointTrajectoryPoint(
        transforms=[Transform(translation=_vector(frames.world_to_enu(*pose_d[:3])),
                              rotation=_quaternion(frames.attitude_to_enu_flu(*pose_d[3:])))],
        velocities=[Twist(linear=_vector(frames.world_to_enu(*rate_d[:3])),
                          angular=_vector(frames.euler_rates_to_enu_flu(*rate_d[3:])))],
        accelerations=[Twist(linear=_vector(frames.world_to_enu(*acceleration_d[:3])),
                             angular=_vector(frames.euler_rates_to_enu_flu(*acceleration_d[3:])))],
        time_from_start=Duration(sec=0, nanosec=0))
    reference = MultiDOFJointTrajectory(header=header, joint_names=[BODY_FRAME], points=[point])
    return state, reference


def _xyz(vector) -> tuple[float, float, float]:
    return vector.x, vector.y, vector.z


def _xyzw(q) -> tuple[float, float, float, float]:
    return q.x, q.y, q.z, q.w


def request_values(state, reference) -> list[float]:
    """The 30 request values (NED/FRD, the HIL protocol's order) of the two request
    messages; ProtocolError if the reference has no point with one pose, rate and
    acceleration.  The Euler angles come back from quaternions, wrapped to (-pi, pi]."""
    if not reference.points or not (len(reference.points[0].transforms) == len(reference.points[0].velocities)
                                    == len(reference.points[0].accelerations) == 1):
        raise ProtocolError("the reference needs one point with one transform, velocity and acceleration")
    point = reference.points[0]
    twist = state.twist.twist
    values = (*frames.world_to_enu(*_xyz(point.transforms[0].translation)),
              *frames.attitude_from_enu_flu(_xyzw(point.transforms[0].rotation)),
              *frames.world_to_enu(*_xyz(point.velocities[0].linear)),
              *frames.euler_rates_to_enu_flu(*_xyz(point.velocities[0].angular)),
              *frames.world_to_enu(*_xyz(point.accelerations[0].linear)),
              *frames.euler_rates_to_enu_flu(*_xyz(point.accelerations[0].angular)),
              *frames.body_to_flu(*_xyz(twist.linear)), *frames.body_to_flu(*_xyz(twist.angular)),
              *frames.world_to_enu(*_xyz(state.pose.pose.position)),
              *frames.attitude_from_enu_flu(_xyzw(state.pose.pose.orientation)))
    return [float(x) for x in values]


def reply_message(t_ns: int, forces):
    """The controller node's JointState: the six motor forces (N, eq 15 order) for the
    request stamped ``t_ns``."""
    from .ros2_types import Header, JointState
    return JointState(header=Header(stamp=to_stamp(t_ns), frame_id=BODY_FRAME), name=list(MOTOR_NAMES),
                      position=[], velocity=[], effort=[float(f) for f in forces])


def reply_forces(reply) -> list[float]:
    """The six motor forces of a reply; ProtocolError naming what is wrong."""
    if list(reply.name) != list(MOTOR_NAMES):
        raise ProtocolError(f"joint names {list(reply.name)}, expected {list(MOTOR_NAMES)}")
    if len(reply.effort) != len(MOTOR_NAMES):
        raise ProtocolError(f"{len(reply.effort)} efforts, expected {len(MOTOR_NAMES)}")
    forces = [float(f) for f in reply.effort]
    if not all(math.isfinite(f) for f in forces):
        raise ProtocolError(f"an effort is NaN or infinite: {forces}")
    return forces

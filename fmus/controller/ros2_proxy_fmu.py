"""Controller FMU that stands for a ROS 2 controller node, over DDS (docs/ros2.md).

It has the controller role's interface (ControllerPorts), so it replaces the
sliding-mode FMU by a change of source in the system file.  Each step it publishes
the controller's inputs as ROS 2 messages stamped with the step's time (ros2_link.py:
the fed-back state as nav_msgs/Odometry, the reference as a one-point
trajectory_msgs/MultiDOFJointTrajectory, in ENU/FLU) and waits, until a wall-clock
deadline, for the node's sensor_msgs/JointState of the six motor forces with the
same stamp.  A node on rmw_cyclonedds_cpp needs nothing of ours: the topics are
ROS 2's DDS names (rt/...), the types its dds_ names, the QoS its default.  The
deadline, miss, fallback and rejection accounting is :class:`RemoteControllerProxy`'s,
as for the UDP board.  The node has no sliding surface to report: the s outputs are 0.

A reply stamped earlier than the current request is late; one stamped later answers
no request sent and is rejected, as is one that is malformed.  Replies already waiting
when a request is sent answer earlier requests, and are late whatever their stamp
(request 0 of initialisation and step 0 share the start time).
"""
from __future__ import annotations

import time as clock

from ..common.fmi_slave import ModelError
from ..common.hil_protocol import ProtocolError
from ..common.ros2_link import (REFERENCE_TOPIC, STATE_TOPIC, THRUSTS_TOPIC, dds_name, default_qos,
                                from_stamp, reply_forces, request_messages, stamp_ns)
from .remote_proxy_fmu import RemoteControllerProxy

try:        # the optional extra 'ros2'; without it the FMU builds, and refuses to initialise
    from ..common import ros2_types
except ImportError as missing:
    ros2_types = None
    MISSING_BINDING = str(missing)

#: The highest DDS domain id (the ROS_DOMAIN_ID range ROS 2 recommends is 0-101; DDS allows 0-232).
MAX_DOMAIN_ID = 232
#: Initialisation waits longer than the UDP proxy's 2 s: the DDS participants must first
#: discover each other (a few hundred ms on one machine, more across a network).
INIT_TIMEOUT = 5.0


class SubjugatorROS2Proxy(RemoteControllerProxy):
    """The controller interface, answered by a ROS 2 node over DDS."""

    description = ("ROS 2 proxy of the controller role: publishes the controller's inputs as ROS 2 "
                   "messages over DDS (docs/ros2.md) and outputs the motor forces a ROS 2 node replies.")
    peer = "ROS 2 node"
    received = "message"
    rejected_meaning = ("number of thrust messages refused: other joint names or number of efforts, an effort "
                        "that is NaN or infinite, or a stamp later than any request sent")
    init_timeout_default = INIT_TIMEOUT

    def __init__(self, **kwargs) -> None:
        self._participant = None
        self._writers: tuple = ()
        self._reader = None
        self._waitset = None
        super().__init__(**kwargs)
        self.ports.surface.set([0.0] * len(self.ports.surface.names))

    def declare_transport(self) -> None:
        self.declare_integer("domain_id", 0, "DDS domain of the ROS 2 node (its ROS_DOMAIN_ID)", minimum=0)

    def check_transport(self) -> None:
        if self.domain_id > MAX_DOMAIN_ID:
            raise ModelError(f"parameter domain_id = {self.domain_id} must be <= {MAX_DOMAIN_ID}")

    def address_text(self) -> str:
        return f"DDS domain {self.domain_id}, topic {THRUSTS_TOPIC}"

    def absent_hint(self) -> str:
        return (f"Is the node (or `subjugator ros2-serve --domain-id {self.domain_id}`) running, on this "
                f"domain and a network both sides' CYCLONEDDS_URI allow?")

    def open(self) -> None:
        if ros2_types is None:
            raise ModelError(f"the cyclonedds Python binding is missing ({MISSING_BINDING}): "
                             f"pip install 'subjugator-fmi[ros2]'")
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic
        JointState, MultiDOFJointTrajectory, Odometry = (ros2_types.JointState, ros2_types.MultiDOFJointTrajectory,
                                                         ros2_types.Odometry)
        qos = default_qos()
        try:
            self._participant = participant = DomainParticipant(self.domain_id)
            state = Topic(participant, dds_name(STATE_TOPIC), Odometry, qos=qos)
            reference = Topic(participant, dds_name(REFERENCE_TOPIC), MultiDOFJointTrajectory, qos=qos)
            thrusts = Topic(participant, dds_name(THRUSTS_TOPIC), JointState, qos=qos)
            self._writers = (DataWriter(participant, reference, qos=qos), DataWriter(participant, state, qos=qos))
            self._reader = DataReader(participant, thrusts, qos=qos)
            self._waitset = WaitSet(participant)
            self._waitset.attach(ReadCondition(self._reader, SampleState.NotRead | ViewState.Any | InstanceState.Any))
        except Exception as error:      # cyclonedds raises DDSException: a bad domain or configuration
            self.close()
            raise ModelError(f"parameter domain_id = {self.domain_id}: cannot join the DDS domain ({error}; "
                             f"CYCLONEDDS_URI sets the network)") from None

    def close(self) -> None:
        # Deleting the participant deletes its readers, writers and topics with it.
        self._waitset = self._reader = None
        self._writers = ()
        self._participant = None

    def exchange(self, sequence: int, time: float, timeout: float) -> list[float] | None:
        from cyclonedds.util import duration
        give_up = clock.perf_counter() + timeout
        t_ns = stamp_ns(time)
        for sample in self._reader.take(N=64):     # waiting before this request: earlier ones' replies
            self._classify(sample, t_ns, time, waiting=True)
        try:
            for writer, message in zip(self._writers, reversed(request_messages(t_ns, self._real[self._request]))):
                writer.write(message)
        except Exception as error:       # a DDS error (resources, shut down): this step misses
            self._last_error = error
            return None
        while (remaining := give_up - clock.perf_counter()) > 0.0:
            self._waitset.wait(duration(nanoseconds=int(remaining * 1e9)))
            for sample in self._reader.take(N=64):
                forces = self._classify(sample, t_ns, time, waiting=False)
                if forces is not None:
                    return forces + [0.0] * len(self.ports.surface.names)
        return None

    def _classify(self, sample, t_ns: int, time: float, waiting: bool) -> list[float] | None:
        """The forces of the reply to the request stamped ``t_ns``, or None, having counted
        ``sample`` as late or rejected."""
        if not sample.sample_info.valid_data:         # a writer gone: no data
            return None
        sender = f"DDS publication {sample.sample_info.publication_handle:#x}"
        stamp = from_stamp(sample.header.stamp)
        if stamp > t_ns:
            self.reject(f"stamp {stamp} ns is later than the newest request's {t_ns} ns (never sent)", sender, time)
            return None
        try:
            forces = reply_forces(sample)
        except ProtocolError as why:
            self.reject(why, sender, time)
            return None
        if stamp < t_ns or waiting:
            self.count_late()
            return None
        return forces

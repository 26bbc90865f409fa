"""``subjugator ros2-serve``: the reference ROS 2 controller node, in plain Python on
the cyclonedds binding (no ROS installation), for the tests and docs/ros2.md.

It does what a ROS 2 node on the vehicle's computer does for the ROS 2 proxy FMU
(fmus/controller/ros2_proxy_fmu.py): subscribes to the state and the reference,
and publishes the motor forces on the thrusts topic with the stamp of the request
they answer (fmus/common/ros2_link.py).  The law is the SMC FMU's, as hil-serve's
(orchestration/external/hil_board.py).  It answers the newest request only: of the
messages waiting it keeps, per topic, the newest stamp, and answers the newest stamp
both topics have, so that after a stall it is back in step at once.
"""
from __future__ import annotations

import sys
import threading

from subjugator.fmus.common.hil_protocol import ProtocolError
from subjugator.fmus.common.ros2_link import (REFERENCE_TOPIC, STATE_TOPIC, THRUSTS_TOPIC, dds_name, default_qos,
                                   from_stamp, reply_message, request_values)
from subjugator.external.hil_board import default_controller

#: Messages read per take() from each reader.
BATCH = 64
#: Wait of one loop turn, s: how soon the node notices it was asked to stop.
POLL_S = 0.2


class ControllerNode:
    """The node's DDS entities on one domain."""

    def __init__(self, domain_id: int = 0) -> None:
        from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        from subjugator.fmus.common.ros2_types import JointState, MultiDOFJointTrajectory, Odometry
        qos = default_qos()
        self.participant = DomainParticipant(domain_id)
        self.state = DataReader(self.participant, Topic(self.participant, dds_name(STATE_TOPIC), Odometry, qos=qos),
                                qos=qos)
        self.reference = DataReader(self.participant, Topic(self.participant, dds_name(REFERENCE_TOPIC),
                                                            MultiDOFJointTrajectory, qos=qos), qos=qos)
        self.thrusts = DataWriter(self.participant, Topic(self.participant, dds_name(THRUSTS_TOPIC), JointState,
                                                          qos=qos), qos=qos)
        self.waitset = WaitSet(self.participant)
        for reader in (self.state, self.reference):
            self.waitset.attach(ReadCondition(reader, SampleState.NotRead | ViewState.Any | InstanceState.Any))
        self.law = default_controller()
        self.answered = 0
        self.refused = 0
        self._states: dict[int, object] = {}
        self._references: dict[int, object] = {}

    def _take(self, reader, into: dict[int, object]) -> None:
        for sample in reader.take(N=BATCH):
            if sample.sample_info.valid_data:
                into[from_stamp(sample.header.stamp)] = sample

    def turn(self, timeout_s: float = POLL_S) -> bool:
        """Wait up to ``timeout_s`` for requests; answer the newest complete one.  True if answered."""
        from cyclonedds.util import duration
        self.waitset.wait(duration(nanoseconds=int(timeout_s * 1e9)))
        self._take(self.state, self._states)
        self._take(self.reference, self._references)
        common = self._states.keys() & self._references.keys()
        if not common:
            return False
        stamp = max(common)
        state, reference = self._states[stamp], self._references[stamp]
        # Older halves can never be completed usefully; keep only what may still pair.
        self._states = {k: v for k, v in self._states.items() if k > stamp}
        self._references = {k: v for k, v in self._references.items() if k > stamp}
        try:
            values = request_values(state, reference)
        except ProtocolError as why:
            self.refused += 1
            print(f"subjugator ros2-serve: refused the request stamped {stamp} ns: {why}", file=sys.stderr)
            return False
        forces = self.law.outputs(values)[:6]
        self.thrusts.write(reply_message(stamp, forces))
        self.answered += 1
        return True

    def serve(self, stop: threading.Event | None = None) -> None:
        """Answer requests until ``stop`` is set (or forever)."""
        while stop is None or not stop.is_set():
            self.turn()


def serve(domain_id: int) -> int:
    """``subjugator ros2-serve``: the node on ``domain_id`` until Ctrl-C."""
    node = ControllerNode(domain_id)
    print(f"subjugator ros2-serve: the SMC answering {dds_name(THRUSTS_TOPIC)} on DDS domain {domain_id} "
          f"(Ctrl-C stops)", flush=True)
    try:
        node.serve()
    except KeyboardInterrupt:
        print(f"subjugator ros2-serve: stopped after {node.answered} replies", file=sys.stderr)
    return 0

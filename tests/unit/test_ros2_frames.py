"""The NED/FRD to ENU/FLU conversion at the ROS boundary (REP 103/105), against the
rotation matrix of the paper's eq 4 (the plant's own kernel)."""
from __future__ import annotations

import numpy as np

from subjugator.fmus.common.kinematics import rotation_body_to_ned
from subjugator.ros2 import frames

#: ENU from NED, and FLU from FRD, as matrices: the definitions REP 103 and 105 give.
ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_FLU = np.diag([1.0, -1.0, -1.0])


def test_the_attitude_quaternion_is_the_eq_4_rotation_between_the_ros_frames() -> None:
    rng = np.random.default_rng(7)
    angles = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(200, 3))
    quaternions = frames.attitude_to_enu_flu(*angles.T)
    for (roll, pitch, yaw), q in zip(angles, quaternions):
        assert abs(np.linalg.norm(q) - 1.0) < 1e-14 and q[3] >= 0.0
        expected = ENU_NED @ rotation_body_to_ned(roll, pitch, yaw) @ FRD_FLU
        assert np.allclose(frames.quaternion_to_matrix(q), expected, atol=1e-14)


def test_a_vehicle_heading_north_level_faces_ros_plus_y() -> None:
    """Yaw 0 (north) is a quarter turn anticlockwise from ROS's x (east), seen from above."""
    q = frames.attitude_to_enu_flu(np.zeros(1), np.zeros(1), np.zeros(1))[0]
    assert np.allclose(frames.quaternion_to_matrix(q) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    assert np.allclose(frames.quaternion_to_matrix(q) @ [0.0, 0.0, 1.0], [0.0, 0.0, 1.0])


def test_world_and_body_vectors_swap_and_flip_and_map_back() -> None:
    ned = np.array([[1.0, 2.0, 3.0], [-4.0, 5.0, -6.0]])
    enu = frames.world_to_enu(*ned.T)
    assert np.array_equal(enu, ned @ ENU_NED.T)
    assert np.array_equal(frames.world_to_enu(*enu.T), ned)
    flu = frames.body_to_flu(*ned.T)
    assert np.array_equal(flu, ned @ FRD_FLU.T) and np.array_equal(frames.body_to_flu(*flu.T), ned)


def test_the_foxglove_layout_shows_only_topics_and_fields_a_run_publishes() -> None:
    """docs/foxglove_layout.json: every panel of its layout is configured, and every topic
    and message path it names is one of orchestration/ros2/topics.py's with that field."""
    import json
    import re

    from subjugator.paths import REPO
    from subjugator.ros2.messages import typestore
    from subjugator.ros2.topics import TOPICS

    layout = json.loads((REPO / "docs" / "foxglove_layout.json").read_text(encoding="utf-8"))
    panels = set(re.findall(r'"([A-Za-z0-9]+![a-z]+)"', json.dumps(layout["layout"])))
    assert panels == set(layout["configById"])
    types = {topic.name: topic.msgtype for topic in TOPICS}
    assert set(layout["configById"]["3D!vehicle"]["topics"]) <= set(types)
    fields = typestore().fielddefs
    plotted = [p["value"] for key, panel in layout["configById"].items() if key.startswith("Plot!")
               for p in panel["paths"]]
    assert len(plotted) == 12
    for value in plotted:
        topic, _, path = value.partition(".")
        msgtype = types[topic]
        for part in path.split("."):
            name = part.split("[")[0]
            kinds = dict((f[0], f[1]) for f in fields[msgtype][1])
            assert name in kinds, (value, name)
            kind = kinds[name]
            if kind[0] == 2:              # a nested message: follow it
                msgtype = kind[1]
            elif kind[0] in (3, 4):       # array or sequence of a message or a base type
                inner = kind[1][0]
                msgtype = inner[1] if inner[0] == 2 else msgtype

"""The NED/FRD to ENU/FLU conversion at the ROS boundary (REP 103/105), against the
rotation matrix of the paper's eq 4 (the plant's own kernel)."""
from __future__ import annotations

import numpy as np

from subjugator.fmus.common.kinematics import rotation_body_to_ned
from subjugator.fmus.common import ros_frames as frames

#: ENU from NED, and FLU from FRD, as matrices: the definitions REP 103 and 105 give.
ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_FLU = np.diag([1.0, -1.0, -1.0])


def test_the_attitude_quaternion_is_the_eq_4_rotation_between_the_ros_frames() -> None:
    rng = np.random.default_rng(7)
    angles = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(200, 3))
    quaternions = np.column_stack(frames.attitude_to_enu_flu(*angles.T))
    for (roll, pitch, yaw), q in zip(angles, quaternions):
        assert abs(np.linalg.norm(q) - 1.0) < 1e-14 and q[3] >= 0.0
        expected = ENU_NED @ rotation_body_to_ned(roll, pitch, yaw) @ FRD_FLU
        assert np.allclose(frames.quaternion_to_matrix(q), expected, atol=1e-14)


def test_a_vehicle_heading_north_level_faces_ros_plus_y() -> None:
    """Yaw 0 (north) is a quarter turn anticlockwise from ROS's x (east), seen from above."""
    q = frames.attitude_to_enu_flu(0.0, 0.0, 0.0)
    assert np.allclose(frames.quaternion_to_matrix(q) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    assert np.allclose(frames.quaternion_to_matrix(q) @ [0.0, 0.0, 1.0], [0.0, 0.0, 1.0])


def test_world_and_body_vectors_swap_and_flip_and_map_back() -> None:
    ned = np.array([[1.0, 2.0, 3.0], [-4.0, 5.0, -6.0]])
    enu = np.column_stack(frames.world_to_enu(*ned.T))
    assert np.array_equal(enu, ned @ ENU_NED.T)
    assert np.array_equal(np.column_stack(frames.world_to_enu(*enu.T)), ned)
    flu = np.column_stack(frames.body_to_flu(*ned.T))
    assert np.array_equal(flu, ned @ FRD_FLU.T) and np.array_equal(np.column_stack(frames.body_to_flu(*flu.T)), ned)
    assert frames.world_to_enu(1.0, 2.0, 3.0) == (2.0, 1.0, -3.0)
    assert frames.body_to_flu(1.0, 2.0, 3.0) == (1.0, -2.0, -3.0)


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


def test_the_euler_angles_come_back_from_the_ros_quaternion() -> None:
    rng = np.random.default_rng(11)
    angles = rng.uniform([-np.pi, -1.5, -np.pi], [np.pi, 1.5, np.pi], size=(500, 3))
    back = np.column_stack(frames.attitude_from_enu_flu(frames.attitude_to_enu_flu(*angles.T)))
    assert np.allclose(back, angles, rtol=0, atol=1e-12)
    # the ENU/FLU Euler angles are (roll, -pitch, pi/2 - yaw): their rates negate pitch and yaw
    enu_angles = np.column_stack(frames.quaternion_to_euler(frames.attitude_to_enu_flu(*angles.T)))
    wrapped = (enu_angles - np.column_stack([angles[:, 0], -angles[:, 1], np.pi / 2 - angles[:, 2]]) + np.pi) \
        % (2 * np.pi) - np.pi
    assert np.allclose(wrapped, 0.0, atol=1e-12)
    assert np.array_equal(np.column_stack(frames.euler_rates_to_enu_flu(*frames.euler_rates_to_enu_flu(*angles.T))),
                          angles)
    one = frames.attitude_from_enu_flu(frames.attitude_to_enu_flu(0.1, -0.2, 3.0))
    assert np.allclose(one, (0.1, -0.2, 3.0), rtol=0, atol=1e-14)

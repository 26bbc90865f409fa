"""`subjugator run --format mcap` and `subjugator export`: the 300 s paper run as a
rosbag2 folder, read back with the independent reader (mcap with mcap-ros2-support, not
rosbags that wrote it): every topic's type, encoding and count, and its values against
the time series of the same run, converted back from ENU/FLU with the matrices of
REP 103/105."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import subjugator
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

from subjugator.fmus.common.kinematics import rotation_body_to_ned
from subjugator.fmus.common.vehicle import NOMINAL, allocation_matrix
from subjugator.reports.files import read_timeseries
from subjugator.fmus.common import ros_frames as frames

EXPECTED_TYPES = {
    "/truth/odometry": "nav_msgs/msg/Odometry", "/estimate/odometry": "nav_msgs/msg/Odometry",
    "/tf": "tf2_msgs/msg/TFMessage", "/controller/wrench": "geometry_msgs/msg/WrenchStamped",
    "/controller/thrusts": "std_msgs/msg/Float64MultiArray", "/reference/pose": "geometry_msgs/msg/PoseStamped",
    "/reference/path": "nav_msgs/msg/Path", "/tracking/error": "geometry_msgs/msg/Vector3Stamped",
    "/imu": "sensor_msgs/msg/Imu", "/depth": "geometry_msgs/msg/PointStamped",
    "/dvl": "geometry_msgs/msg/Vector3Stamped"}
STATE_TOPICS = ("/truth/odometry", "/estimate/odometry", "/tf", "/controller/wrench", "/controller/thrusts",
                "/reference/pose", "/tracking/error")
ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
FRD_FLU = np.diag([1.0, -1.0, -1.0])


def read_bag(path: Path) -> tuple[dict, dict[str, list]]:
    """Each channel's (schema name, schema encoding, message encoding, count), and every
    topic's (log time, decoded message) list."""
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        channels = {c.topic: (summary.schemas[c.schema_id].name, summary.schemas[c.schema_id].encoding,
                              c.message_encoding, summary.statistics.channel_message_counts.get(c.id, 0))
                    for c in summary.channels.values()}
        messages: dict[str, list] = {topic: [] for topic in channels}
        for _, channel, message, decoded in reader.iter_decoded_messages():
            messages[channel.topic].append((message.log_time, decoded))
    return channels, messages


@pytest.fixture(scope="module")
def paper_log(tmp_path_factory) -> tuple[Path, object, dict, dict]:
    out = tmp_path_factory.mktemp("paper_mcap")
    done = subjugator("run", "--format", "mcap", "--output-interval", "0.1", "--no-plots", "--out", str(out))
    assert done.returncode == 0, done.stderr
    series = read_timeseries(out / "timeseries.parquet")
    channels, messages = read_bag(out / "rosbag" / "rosbag.mcap")
    return out, series, channels, messages


def _stamp(message) -> int:
    return message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec


def _attitude_back(q) -> np.ndarray:
    """R_NED_FRD from a q_ENU_FLU."""
    return ENU_NED @ frames.quaternion_to_matrix([q.x, q.y, q.z, q.w]) @ FRD_FLU


def test_every_topic_has_its_ros_type_cdr_and_its_count(paper_log) -> None:
    out, series, channels, messages = paper_log
    rows = len(series.data)
    assert rows == 3001
    expected_counts = {topic: rows for topic in STATE_TOPICS}
    expected_counts["/reference/path"] = 1
    # the sensors at their own rate: one message per sample of the whole run (every step,
    # not every kept row), which the final counter value counts
    expected_counts["/imu"] = int(series.column("plant.count_gyro")[-1])
    expected_counts["/depth"] = int(series.column("plant.count_depth")[-1])
    expected_counts["/dvl"] = int(series.column("plant.count_dvl")[-1])
    assert expected_counts["/imu"] == 30000 and expected_counts["/dvl"] == 0
    assert {t: c[0] for t, c in channels.items()} == EXPECTED_TYPES
    assert all(c[1] == "ros2msg" and c[2] == "cdr" for c in channels.values())
    assert {t: c[3] for t, c in channels.items()} == expected_counts
    assert {t: len(m) for t, m in messages.items()} == expected_counts
    metadata = yaml.safe_load((out / "rosbag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert metadata["storage_identifier"] == "mcap" and metadata["relative_file_paths"] == ["rosbag.mcap"]
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in metadata["topics_with_message_count"]} \
        == expected_counts
    qos = {t["topic_metadata"]["name"]: yaml.safe_load(t["topic_metadata"]["offered_qos_profiles"])[0]
           for t in metadata["topics_with_message_count"]}
    # ROS 2's default: reliable (1), volatile (2), keep last (1) 10; the path latched (transient local, 1)
    assert qos["/truth/odometry"]["reliability"] == 1 and qos["/truth/odometry"]["durability"] == 2
    assert qos["/truth/odometry"]["history"] == 1 and qos["/truth/odometry"]["depth"] == 10
    assert qos["/reference/path"]["durability"] == 1 and qos["/reference/path"]["depth"] == 1


def test_the_odometry_equals_the_time_series(paper_log) -> None:
    _, series, _, messages = paper_log
    time_ns = [int(round(t * 1e9)) for t in series.column("time")]
    for topic, component, child in (("/truth/odometry", "plant", "base_link"),
                                    ("/estimate/odometry", "estimator", "base_link_estimate")):
        got = messages[topic]
        assert [log for log, _ in got] == time_ns and [_stamp(m) for _, m in got] == time_ns
        assert {(m.header.frame_id, m.child_frame_id) for _, m in got} == {("map", child)}
        c = {n: series.column(f"{component}.{n}") for n in ("x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w",
                                                             "p", "q", "r")}
        position = np.array([[m.pose.pose.position.x, m.pose.pose.position.y, m.pose.pose.position.z] for _, m in got])
        assert np.array_equal(position @ ENU_NED.T, np.column_stack([c["x"], c["y"], c["z"]]))
        linear = np.array([[m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.linear.z] for _, m in got])
        angular = np.array([[m.twist.twist.angular.x, m.twist.twist.angular.y, m.twist.twist.angular.z]
                            for _, m in got])
        assert np.array_equal(linear @ FRD_FLU.T, np.column_stack([c["u"], c["v"], c["w"]]))
        assert np.array_equal(angular @ FRD_FLU.T, np.column_stack([c["p"], c["q"], c["r"]]))
        for i in range(0, len(got), 37):
            expected = rotation_body_to_ned(c["roll"][i], c["pitch"][i], c["yaw"][i])
            assert np.allclose(_attitude_back(got[i][1].pose.pose.orientation), expected, rtol=0, atol=1e-14)
    estimate = messages["/estimate/odometry"]
    pose_variance = np.array([np.diag(np.reshape(m.pose.covariance, (6, 6))) for _, m in estimate])
    twist_variance = np.array([np.diag(np.reshape(m.twist.covariance, (6, 6))) for _, m in estimate])
    p = {n: series.column(f"estimator.P_{n}") for n in ("x", "y", "z", "roll", "pitch", "yaw", "u", "v", "w",
                                                         "p", "q", "r")}
    assert np.array_equal(pose_variance, np.column_stack([p["y"], p["x"], p["z"], p["roll"], p["pitch"], p["yaw"]]))
    assert np.array_equal(twist_variance, np.column_stack([p[n] for n in "uvwpqr"]))
    assert pose_variance.min() > 0.0
    truth = messages["/truth/odometry"]
    assert not any(np.any(m.pose.covariance) for _, m in truth)


def test_wrench_thrusts_reference_path_error_and_tf_match_the_time_series(paper_log) -> None:
    _, series, _, messages = paper_log
    motors = np.column_stack([series.column(f"controller.{m}") for m in ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF",
                                                                         "f_zB")])
    thrusts = np.array([m.data for _, m in messages["/controller/thrusts"]])
    assert np.array_equal(thrusts, motors)
    assert messages["/controller/thrusts"][0][1].layout.dim[0].label == "f_xL f_xR f_yT f_yB f_zF f_zB"
    tau = motors @ allocation_matrix(NOMINAL).T        # eq 14, FRD
    wrench = np.array([[m.wrench.force.x, m.wrench.force.y, m.wrench.force.z,
                        m.wrench.torque.x, m.wrench.torque.y, m.wrench.torque.z]
                       for _, m in messages["/controller/wrench"]])
    assert np.allclose(wrench[:, :3] @ FRD_FLU.T, tau[:, :3], rtol=0, atol=1e-12)
    assert np.allclose(wrench[:, 3:] @ FRD_FLU.T, tau[:, 3:], rtol=0, atol=1e-12)
    desired = np.column_stack([series.column(f"guidance.{n}_d") for n in "xyz"])
    (_, path), = messages["/reference/path"]
    assert len(path.poses) == len(series.data) and path.header.frame_id == "map"
    points = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in path.poses])
    assert np.array_equal(points @ ENU_NED.T, desired)
    poses = np.array([[m.pose.position.x, m.pose.position.y, m.pose.position.z]
                      for _, m in messages["/reference/pose"]])
    assert np.array_equal(poses, points)
    truth = np.column_stack([series.column(f"plant.{n}") for n in "xyz"])
    error = np.array([[m.vector.x, m.vector.y, m.vector.z] for _, m in messages["/tracking/error"]])
    assert np.allclose(error @ ENU_NED.T, truth - desired, rtol=0, atol=1e-12)
    last_tf = messages["/tf"][-1][1].transforms
    assert [(t.header.frame_id, t.child_frame_id) for t in last_tf] == [("map", "base_link"),
                                                                        ("map", "base_link_estimate")]
    assert np.array_equal([last_tf[0].transform.translation.x, last_tf[0].transform.translation.y,
                           last_tf[0].transform.translation.z], truth[-1] @ ENU_NED.T)


def test_the_sensors_carry_the_measurements_at_their_sample_times(paper_log) -> None:
    _, series, _, messages = paper_log
    imu = {log: m for log, m in messages["/imu"]}
    depth = {log: m for log, m in messages["/depth"]}
    assert len(imu) == 30000 and min(imu) == 10_000_000 and max(imu) == 300_000_000_000
    checked = 0
    for i in range(1, len(series.data), 10):
        t_ns = int(round(series.column("time")[i] * 1e9))
        m = imu[t_ns]
        assert m.header.frame_id == "base_link" and m.linear_acceleration_covariance[0] == -1.0
        assert [m.angular_velocity.x, -m.angular_velocity.y, -m.angular_velocity.z] == \
            [series.column(f"plant.{n}_meas")[i] for n in "pqr"]
        expected = rotation_body_to_ned(*(series.column(f"plant.{n}_meas")[i] for n in ("roll", "pitch", "yaw")))
        assert np.allclose(_attitude_back(m.orientation), expected, rtol=0, atol=1e-14)
        assert -depth[t_ns].point.z == series.column("plant.z_meas")[i] and np.isnan(depth[t_ns].point.x)
        checked += 1
    assert checked == 300


def test_export_converts_the_run_on_disk(paper_log, tmp_path: Path) -> None:
    out, series, _, messages = paper_log
    target = tmp_path / "exported"
    done = subjugator("export", str(out), "--format", "mcap", "--out", str(target))
    assert done.returncode == 0, done.stderr
    channels, exported = read_bag(target / "exported.mcap")
    assert {t: c[0] for t, c in channels.items()} == EXPECTED_TYPES
    for topic in STATE_TOPICS:
        assert len(exported[topic]) == len(series.data)
    assert [(log, m.pose.pose.position.x) for log, m in exported["/truth/odometry"]] == \
        [(log, m.pose.pose.position.x) for log, m in messages["/truth/odometry"]]
    # from the kept rows, one sensor message per row (the counter rose between any two)
    assert len(exported["/imu"]) == len(series.data) - 1
    assert "at their own rates" in done.stderr


def test_a_record_that_no_topic_can_be_made_of_is_refused_before_running(tmp_path: Path) -> None:
    done = subjugator("run", "--format", "mcap", "--record", "guidance.x_d", "--stop-time", "1",
                      "--out", str(tmp_path / "run"))
    assert done.returncode == 2
    assert done.stderr.strip() == ("subjugator run: --format mcap: the recorded signals hold none of the signals "
                                   "a ROS 2 topic needs (e.g. plant.x ... plant.r for /truth/odometry; "
                                   "docs/ros2.md lists them)")
    assert not (tmp_path / "run").exists()


def test_the_log_keeps_to_the_recorded_signals(tmp_path: Path) -> None:
    done = subjugator("run", "--format", "mcap", "--record", "controller.*", "--stop-time", "1",
                      "--tracking-bound", "inf", "--no-plots", "--output-interval", "0.1", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    channels, messages = read_bag(tmp_path / "rosbag" / "rosbag.mcap")
    assert {t: c[3] for t, c in channels.items()} == {"/controller/wrench": 11, "/controller/thrusts": 11}

"""A run as a rosbag2 folder: one MCAP file of CDR-encoded ROS 2 messages and the
metadata.yaml that ``ros2 bag info`` and ``ros2 bag play`` read, written by rosbags
into the run's folder BAG_FOLDER (rosbags names the MCAP file after the folder:
rosbag/rosbag.mcap).

The state topics (odometry, wrench, thrusts, reference, error, tf) are written at the
run's output interval, the rows its time series keeps; the sensors at their own rates,
one message each time their sample counter rises in the rows given (every step of a
run in memory; the kept rows of a run read back from disk, so a sensor faster than the
output interval is then logged at that interval).
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np

from subjugator.engine.result import RunResult
from subjugator.errors import ConfigurationError
from subjugator.reports.files import kept_rows, select_columns

from .messages import RunMessages, typestore
from .topics import Topic

#: The rosbag2 metadata version written (rosbags writes 8 or 9): 8 is the oldest it
#: writes, read by the ros2 bag of Iron and later, whose QoS entries it spells as they do.
METADATA_VERSION = 8


def qos_profile(topic: Topic):
    """ROS 2's default QoS (reliable, volatile, keep last 10); the latched path keeps its
    one message for late subscribers (transient local, keep last 1)."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
    never = QosTime(sec=0, nsec=0)
    return Qos(history=QosHistory.KEEP_LAST, depth=1 if topic.latched else 10,
               reliability=QosReliability.RELIABLE,
               durability=QosDurability.TRANSIENT_LOCAL if topic.latched else QosDurability.VOLATILE,
               deadline=never, lifespan=never, liveliness=QosLiveliness.AUTOMATIC,
               liveliness_lease_duration=never, avoid_ros_namespace_conventions=False)


def topic_rows(messages: RunMessages, topic: Topic, data: np.ndarray, every: int) -> np.ndarray:
    """The rows of ``data`` that ``topic`` has a message for."""
    if topic.rate in ("output", "once"):
        return np.asarray(kept_rows(len(data), every), dtype=np.intp)
    return messages.sample_rows(topic, data)


def check_topics(columns: list[str], what: str) -> None:
    """Refuse, in one line, ``columns`` that no ROS 2 topic can be made of."""
    if not RunMessages(columns).topics:
        raise ConfigurationError(f"{what} hold none of the signals a ROS 2 topic needs (e.g. plant.x ... "
                                 f"plant.r for /truth/odometry; docs/ros2.md lists them)")


def write_bag(result: RunResult, directory: Path, *, every: int = 1, record: tuple[str, ...] = ()) -> dict[str, int]:
    """``result`` (its columns matching ``record``, as the time series keeps them) as the
    rosbag2 folder ``directory`` (replaced if it is one; written beside it first, then
    renamed, so it is whole or absent).  Returns each topic's count."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    directory = Path(directory)
    if record:
        keep = select_columns(result.columns, record)
        result = RunResult([result.columns[i] for i in keep], result.data[:, keep], result.order,
                           result.wall_time_s, result.steps)
    check_topics(result.columns, f"{directory}: the run's recorded signals")
    messages = RunMessages(result.columns)
    staging = directory.with_name(f".{directory.name}.partial")
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir(parents=True)
    counts: dict[str, int] = {}
    store = typestore()
    try:
        writer = Writer(staging / directory.name, version=METADATA_VERSION, storage_plugin=StoragePlugin.MCAP)
        with writer:
            for topic in messages.topics:
                connection = writer.add_connection(topic.name, topic.msgtype, typestore=store,
                                                   offered_qos_profiles=[qos_profile(topic)])
                rows = result.data[topic_rows(messages, topic, result.data, every)]
                counts[topic.name] = 0
                for time_ns, message in messages.messages(topic, rows):
                    writer.write(connection, time_ns, store.serialize_cdr(message, topic.msgtype))
                    counts[topic.name] += 1
        if directory.is_dir() and (directory / "metadata.yaml").is_file():
            shutil.rmtree(directory)
        elif directory.exists():
            raise ConfigurationError(f"{directory} exists and is no rosbag2 folder; not replaced")
        (staging / directory.name).rename(directory)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return counts

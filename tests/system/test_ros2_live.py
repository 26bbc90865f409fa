"""`subjugator run --live`: a Foxglove WebSocket client subscribed to the live view gets
the seven state topics as CDR messages with their ros2msg schemas, which an independent
decoder (mcap-ros2-support's) reads back to the values of the run's time series."""
from __future__ import annotations

import json
import socket
import subprocess
from pathlib import Path

import numpy as np
from mcap_ros2._dynamic import generate_dynamic

from subjugator.paths import REPO
from subjugator.process import subjugator_command
from subjugator.reports.files import read_timeseries
from subjugator.ros2.live import LIVE_TOPICS
from subjugator.ros2.live_client import LiveSubscriber


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_a_live_client_receives_the_state_topics_of_the_run(tmp_path: Path) -> None:
    port = _free_port()
    client = LiveSubscriber(port, keep=100_000)
    client.start()
    done = subprocess.run(subjugator_command("run", "--live", f"127.0.0.1:{port}", "--real-time", "4",
                                             "--stop-time", "20", "--tracking-bound", "inf", "--no-plots",
                                             "--output-interval", "0", "--format", "csv", "--out", str(tmp_path)),
                          cwd=REPO, capture_output=True, text=True, timeout=180)
    client.stop.set()
    client.join(timeout=10)
    assert done.returncode == 0, done.stderr
    assert f"live view on ws://127.0.0.1:{port}" in done.stderr
    assert client.connected.is_set()
    advertised = {c["topic"]: c for c in client.channels.values()}
    assert set(advertised) == set(LIVE_TOPICS)
    assert all(c["encoding"] == "cdr" and c["schemaEncoding"] == "ros2msg" for c in advertised.values())
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    # 5 s of wall time at most 10 publications a second: each a message on every topic
    publications = metrics["live_publications"]
    assert 5 <= publications <= 10 * metrics["wall_time_s"] + 1
    topics = [topic for topic, _, _ in client.received]
    assert 0 < len(client.received) <= publications * len(LIVE_TOPICS)
    # every publication has a message on each topic (the client may subscribe, or the run end,
    # between two topics of one publication)
    counts = [topics.count(t) for t in LIVE_TOPICS]
    assert max(counts) - min(counts) <= 1 and min(counts) >= 3, counts
    series = read_timeseries(tmp_path / "timeseries.csv")
    rows = {int(round(t * 1e9)): i for i, t in enumerate(series.column("time"))}
    decode = generate_dynamic("nav_msgs/msg/Odometry", advertised["/truth/odometry"]["schema"])
    odometry = [(log_time, decode["nav_msgs/msg/Odometry"](payload))
                for topic, log_time, payload in client.received if topic == "/truth/odometry"]
    assert len(odometry) >= 3
    for log_time, message in odometry:
        i = rows[log_time]          # a step of the run, stamped with its simulated time
        assert message.header.stamp.sec * 1_000_000_000 + message.header.stamp.nanosec == log_time
        assert [message.pose.pose.position.x, message.pose.pose.position.y, message.pose.pose.position.z] == \
            [series.column("plant.y")[i], series.column("plant.x")[i], -series.column("plant.z")[i]]
    times = [log_time for log_time, _ in odometry]
    assert times == sorted(times) and times[-1] - times[0] > 10e9       # spread over the run
    assert np.isfinite(metrics["live_busy_s"]) and metrics["live_busy_s"] < metrics["wall_time_s"]

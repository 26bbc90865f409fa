"""The ROS 2 proxy FMU closes the paper's loop against the reference node
(`subjugator ros2-serve`) over DDS on the loopback, paced to the wall clock; a node
killed mid-run fails the run, and an absent one fails initialisation, each in one line.

The deadline is lenient, as in the UDP proxy's tests (tests/system/test_hil.py): the
test judges the loop and the accounting, not this shared machine's scheduling.  The
whole 60 s mission is paced at three times real time (a step every 3.3 ms of wall
time, above the node's 2.5 ms 99th-percentile round trip), so that it takes 20 s; the
default 5 ms deadline at real time is measured by `benchmarks/hil_realtime.py
--transport ros2` (results/ros2)."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path
from typing import Iterator

import pytest
from helpers import subjugator

from subjugator.fmus.common.ros2_link import LOOPBACK_CONFIG
from subjugator.paths import REPO
from subjugator.process import subjugator_command

LENIENT_DEADLINE = 1.0
#: The pacing of the whole-mission test: three times real time.
PACING = 3.0
#: A domain of its own per test process, so that two checkouts testing at once do not answer
#: each other's requests.
DOMAIN = 40 + os.getpid() % 150


@pytest.fixture(autouse=True)
def loopback(monkeypatch) -> None:
    """Both sides on the loopback only, with unicast discovery."""
    monkeypatch.setenv("CYCLONEDDS_URI", LOOPBACK_CONFIG)


def start_node() -> subprocess.Popen:
    node = subprocess.Popen(subjugator_command("ros2-serve", "--domain-id", str(DOMAIN)), cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = node.stdout.readline()
    if f"DDS domain {DOMAIN}" not in line:
        node.kill()
        raise AssertionError(f"ros2-serve did not start: {line!r} {node.stderr.read()[-2000:]}")
    return node


@pytest.fixture
def node() -> Iterator[subprocess.Popen]:
    server = start_node()
    try:
        yield server
    finally:
        server.kill()
        server.wait(timeout=10)


def ros2_run(out: Path, *extra: str) -> list[str]:
    return ["run", "--replace", "controller=ros2", "--set", f"controller.domain_id={DOMAIN}", "--no-plots",
            "--output-interval", "0.1", "--format", "parquet", "--out", str(out), *extra]


def test_the_node_closes_the_paper_loop_over_dds_paced_to_the_wall_clock(node, tmp_path: Path) -> None:
    start = time.perf_counter()
    done = subjugator(*ros2_run(tmp_path, "--set", f"controller.deadline={LENIENT_DEADLINE}",
                                "--real-time", str(PACING), "--stop-time", "60"), timeout=240)
    wall = time.perf_counter() - start
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["steps"] == 6000
    assert wall >= 60.0 / PACING                         # paced: not faster than the wall clock allows
    assert metrics["settling_time_combined_s"] is not None and metrics["settling_time_combined_s"] <= 11.0
    assert metrics["controller.missed_deadlines"] == 0
    assert metrics["controller.rejected_replies"] == 0 and metrics["controller.late_replies"] == 0
    assert metrics["final_position_error_m"] < 0.1
    assert 0.0 <= metrics["lateness_p50_s"] <= metrics["lateness_p99_s"] <= metrics["lateness_max_s"]
    print(f"ROS 2 loop: settled {metrics['settling_time_combined_s']} s, lateness p99 "
          f"{metrics['lateness_p99_s'] * 1e3:.2f} ms, max {metrics['lateness_max_s'] * 1e3:.2f} ms")


def test_a_killed_node_fails_the_run(node, tmp_path: Path) -> None:
    run = subprocess.Popen(subjugator_command(*ros2_run(tmp_path, "--set", "controller.deadline=0.05",
                                                        "--real-time", "1", "--stop-time", "30",
                                                        "--tracking-bound", "inf")),
                           cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(6.0)          # start-up (about 2 s) and a few seconds of the loop
        node.send_signal(signal.SIGKILL)
        _, stderr = run.communicate(timeout=120)
    finally:
        run.kill()
    assert run.returncode == 1, stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("subjugator run: failed: controller: fmi2DoStep at t = ") and "miss share" in last, last
    assert f"no valid reply from DDS domain {DOMAIN}, topic /subjugator/controller/thrusts" in last, last
    assert "so the run shows the fallback, not the ROS 2 node" in last, last
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "failed" and 1.0 < metrics["reached_time_s"] < 29.0
    assert 5 <= metrics["controller.missed_deadlines"] <= 7     # the row of the failing step is not kept


def test_without_a_node_initialisation_fails_saying_where_it_looked(tmp_path: Path) -> None:
    done = subjugator(*ros2_run(tmp_path, "--set", "controller.init_timeout=1", "--stop-time", "1"))
    assert done.returncode != 0
    last = done.stderr.strip().splitlines()[-1]
    assert f"no reply from the ROS 2 node at DDS domain {DOMAIN}, topic /subjugator/controller/thrusts within " \
           f"init_timeout = 1 s" in last, last
    assert f"subjugator ros2-serve --domain-id {DOMAIN}" in last and "Traceback" not in done.stderr

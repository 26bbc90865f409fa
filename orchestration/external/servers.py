"""The HIL board and the ROS 2 controller node as processes beside a run: what a test or
a benchmark starts so that the proxy FMUs (fmus/controller/hil_proxy_fmu.py,
ros2_proxy_fmu.py) have someone to talk to.
"""
from __future__ import annotations

import contextlib
import os
import re
import subprocess
from typing import Iterator

from subjugator.paths import REPO
from subjugator.process import subjugator_command


@contextlib.contextmanager
def hil_board() -> Iterator[int]:
    """`subjugator hil-serve` on a free loopback port, standing in for the HIL board;
    yields the port and stops the board afterwards."""
    server = subprocess.Popen(subjugator_command("hil-serve", "--port", "0"), cwd=REPO,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = server.stdout.readline()
        found = re.search(r"udp://127\.0\.0\.1:(\d+)", line)
        if not found:
            server.kill()
            raise RuntimeError(f"hil-serve did not say where it listens: {line!r} {server.stderr.read()[-2000:]}")
        yield int(found.group(1))
    finally:
        server.kill()
        server.wait(timeout=10)


#: The stand-in ROS 2 node's DDS domain: one per process that starts it, so that two
#: checkouts testing or measuring at once do not answer each other.
NODE_DOMAIN = 40 + os.getpid() % 150


@contextlib.contextmanager
def ros2_node() -> Iterator[int]:
    """`subjugator ros2-serve` on the loopback, standing in for the ROS 2 controller node;
    yields its DDS domain.  The processes started meanwhile inherit CYCLONEDDS_URI, the
    loopback configuration."""
    from subjugator.fmus.common.ros2_link import LOOPBACK_CONFIG
    saved = os.environ.get("CYCLONEDDS_URI")
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_CONFIG
    server = subprocess.Popen(subjugator_command("ros2-serve", "--domain-id", str(NODE_DOMAIN)), cwd=REPO,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = server.stdout.readline()
        if f"DDS domain {NODE_DOMAIN}" not in line:
            raise RuntimeError(f"ros2-serve did not start: {line!r}")
        yield NODE_DOMAIN
    finally:
        server.kill()
        server.wait(timeout=10)
        if saved is None:
            os.environ.pop("CYCLONEDDS_URI", None)
        else:
            os.environ["CYCLONEDDS_URI"] = saved

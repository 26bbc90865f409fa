"""``subjugator run --live``: the run streamed to Foxglove over its WebSocket protocol
(foxglove-sdk) while it runs, as the same ROS 2 messages as the log (CDR, ros2msg
schemas), so that docs/foxglove_layout.json shows it as it shows a log.

The view is decimated by wall-clock time: at most LIVE_RATE_HZ publications a second,
each the latest step's state topics, whatever the run's pace, and fewer when one
publication costs more than LIVE_BUDGET of the time to the next: the next waits until
the last one's cost is that share of the interval.  A display refreshes at tens of hertz;
publishing every step of an unpaced run (3,000 steps a second) would cost the run more
than the view gains, and on a busy machine a publication costs several times what it
does on an idle one.  The sensors and the reference path (known only at the end) are
left to the log.

What the view costs at its start is paid mostly before the run: the server starts when
the view is made (a taken port is refused before anything runs), and a thread loads the
ROS 2 type store and compiles its serialisers (rosbags generates them at first use)
while the FMUs load; the run's first step waits for that thread only if it is not done.
"""
from __future__ import annotations

import sys
import threading
import time as clock

import numpy as np

from subjugator.engine.execution import Execution, Observer
from subjugator.errors import ConfigurationError

from .messages import RunMessages, typestore

#: Publications per second of wall-clock time, at most: what a plot or a 3-D view needs to
#: look live, and few enough that a run at a hundred times real time barely notices them.
LIVE_RATE_HZ = 10.0
#: Share of the wall time the publications may take, at most: half the 10 % the view may
#: cost a run in all, the other half left to its start (imports, type store, server).
LIVE_BUDGET = 0.05
#: Where the view listens unless told: Foxglove's default address.
DEFAULT_ADDRESS = "127.0.0.1:8765"
#: The topics the live view publishes: the state topics of the log.
LIVE_TOPICS = ("/truth/odometry", "/estimate/odometry", "/tf", "/controller/wrench", "/controller/thrusts",
               "/reference/pose", "/tracking/error")


def parse_address(text: str) -> tuple[str, int]:
    """HOST:PORT (PORT 0: any free port), refused in one line if it is not one."""
    host, _, port = text.rpartition(":")
    if not host or not port.isdigit() or int(port) > 65535:
        raise ConfigurationError(f"--live {text}: expected HOST:PORT, e.g. {DEFAULT_ADDRESS}")
    return host, int(port)


class LiveView(Observer):
    """Publishes the latest state topics to a Foxglove WebSocket server, decimated."""

    def __init__(self, address: str = DEFAULT_ADDRESS, rate_hz: float = LIVE_RATE_HZ) -> None:
        began = clock.perf_counter()
        self.host, self.port = parse_address(address)
        self.period_s = 1.0 / rate_hz
        self.published = 0
        import foxglove
        self._context = foxglove.Context()       # kept: its channels close with it
        try:
            self.server = foxglove.start_server(name="subjugator", host=self.host, port=self.port,
                                                context=self._context)
        except Exception as error:      # the port is taken, the host is not ours
            raise ConfigurationError(f"--live {self.host}:{self.port}: cannot serve there ({error})") from None
        self._warm = threading.Thread(target=_compile_serialisers, name="live view warm-up", daemon=True)
        self._warm.start()
        #: Wall time the view took from the run: its start here, the wait for the warm-up, its hooks.
        self.busy_s = clock.perf_counter() - began
        self._channels: list[tuple[object, object]] = []
        self._next = 0.0
        self._row = np.zeros(0)
        self._latest = np.zeros(0)

    def started(self, execution: Execution) -> None:
        began = clock.perf_counter()
        import foxglove
        self._warm.join()
        messages = RunMessages(execution.columns)
        self._messages = messages
        store = typestore()
        for topic in messages.topics:
            if topic.name in LIVE_TOPICS:
                definition, _ = store.generate_msgdef(topic.msgtype, ros_version=2)
                schema = foxglove.Schema(name=topic.msgtype, encoding="ros2msg", data=definition.encode())
                channel = foxglove.Channel(topic.name, schema=schema, message_encoding="cdr", context=self._context)
                self._channels.append((topic, channel))
        self._latest = execution.latest
        self._row = np.zeros((1, len(execution.columns)))
        print(f"subjugator run: live view on ws://{self.host}:{self.server.port} (Foxglove: Open connection, "
              f"then docs/foxglove_layout.json)", file=sys.stderr, flush=True)
        self._next = clock.perf_counter()
        self.busy_s += self._next - began
        self.step_complete(0, execution.start_time)

    def step_complete(self, k: int, t: float) -> None:
        now = clock.perf_counter()
        if now < self._next:
            return
        row = self._row
        row[0, 0] = t
        row[0, 1:] = self._latest
        store = typestore()
        for topic, channel in self._channels:
            for time_ns, message in self._messages.messages(topic, row):
                channel.log(bytes(store.serialize_cdr(message, topic.msgtype)), log_time=time_ns)
        self.published += 1
        cost = clock.perf_counter() - now
        self.busy_s += cost
        self._next = now + max(self.period_s, cost / LIVE_BUDGET)

    def finished(self, execution: Execution, error: BaseException | None) -> None:
        if self.server is not None:
            began = clock.perf_counter()
            self.server.stop()
            self.server = None
            self.busy_s += clock.perf_counter() - began


def _compile_serialisers() -> None:
    """Load the type store and serialise one message of each live topic (of zeros), so that
    rosbags has generated the serialisers before the run needs them."""
    from .topics import TOPICS
    live = [topic for topic in TOPICS if topic.name in LIVE_TOPICS]
    columns = ["time", *dict.fromkeys(name for topic in live for name in topic.needs)]
    messages = RunMessages(columns)
    store = typestore()
    zeros = np.zeros((1, len(columns)))
    for topic in live:
        for _, message in messages.messages(topic, zeros):
            store.serialize_cdr(message, topic.msgtype)

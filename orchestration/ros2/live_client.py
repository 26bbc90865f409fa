"""A minimal Foxglove WebSocket client (subprotocol foxglove.sdk.v1, on tornado) that
subscribes to every channel a live view advertises and keeps what it receives: how the
tests and benchmarks/live_view.py check `subjugator run --live` as Foxglove would see it.
"""
from __future__ import annotations

import json
import struct
import threading
import time

#: The WebSocket subprotocol foxglove-sdk's server speaks (it refuses the older
#: foxglove.websocket.v1 name); its messages are those of Foxglove's ws-protocol.
SUBPROTOCOL = "foxglove.sdk.v1"
#: Opcode of a binary "message data" frame: opcode (1 byte), subscription id (uint32 LE),
#: log time (uint64 LE, ns), payload.
MESSAGE_DATA = 1


class LiveSubscriber(threading.Thread):
    """Connects to ws://127.0.0.1:PORT (retrying until ``connect_timeout_s``), subscribes to
    every advertised channel, and keeps up to ``keep`` (topic, log time, payload) messages."""

    def __init__(self, port: int, keep: int = 0, connect_timeout_s: float = 60.0) -> None:
        super().__init__(daemon=True)
        self.port = port
        self.keep = keep
        self.connect_timeout_s = connect_timeout_s
        self.count = 0
        self.channels: dict[int, dict] = {}          # channel id -> its advertisement
        self.received: list[tuple[str, int, bytes]] = []
        self.connected = threading.Event()
        self.stop = threading.Event()
        self._topics: dict[int, str] = {}            # subscription id -> topic

    def run(self) -> None:
        import asyncio
        asyncio.run(self._main())

    async def _main(self) -> None:
        import asyncio

        from tornado.websocket import websocket_connect
        deadline = time.monotonic() + self.connect_timeout_s
        connection = None
        while connection is None and time.monotonic() < deadline and not self.stop.is_set():
            try:
                connection = await websocket_connect(f"ws://127.0.0.1:{self.port}",
                                                     subprotocols=[SUBPROTOCOL])
            except OSError:
                await asyncio.sleep(0.05)
        if connection is None:
            return
        self.connected.set()
        while not self.stop.is_set():
            message = await connection.read_message()
            if message is None:              # the server stopped with the run
                return
            if isinstance(message, bytes):
                if message[0] == MESSAGE_DATA:
                    self.count += 1
                    if len(self.received) < self.keep:
                        subscription, log_time = struct.unpack_from("<IQ", message, 1)
                        self.received.append((self._topics[subscription], log_time, message[13:]))
                continue
            content = json.loads(message)
            if content.get("op") == "advertise":
                subscriptions = []
                for channel in content["channels"]:
                    subscription = len(self._topics) + 1
                    self._topics[subscription] = channel["topic"]
                    self.channels[channel["id"]] = channel
                    subscriptions.append({"id": subscription, "channelId": channel["id"]})
                await connection.write_message(json.dumps({"op": "subscribe", "subscriptions": subscriptions}))

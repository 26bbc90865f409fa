"""Controller FMU that stands for a controller running elsewhere (hardware in the loop).

It has the controller role's interface (ControllerPorts), so it replaces the
sliding-mode FMU by a change of source in the system file.  Each step it
sends the 30 inputs to the board over UDP (docs/hil_protocol.md) and waits,
until a wall-clock deadline, for the reply that carries the six motor
forces and s.  A reply is taken from any UDP port of the board's address.
A datagram that is malformed, of another version, from another address or
answers no request sent is rejected; the deadline, miss, fallback and
rejection accounting is :class:`RemoteControllerProxy`'s (remote_proxy_fmu.py),
which the ROS 2 proxy shares.  If no board answers at initialisation,
initialisation fails with a message saying where it looked.
"""
from __future__ import annotations

import socket
import sys
import time as clock

from pythonfmu import Fmi2Causality, Fmi2Variability, String
from pythonfmu.enums import Fmi2Initial

from ..common.fmi_slave import ModelError
from ..common.hil_protocol import (DEFAULT_PORT, REPLY_SIZE, LateReply, ProtocolError, check_reply,
                                   encode_request)
from .remote_proxy_fmu import DEADLINE, MAX_MISS_SHARE, MISS_WINDOW, RemoteControllerProxy

__all__ = ["SubjugatorHILProxy", "DEADLINE", "MAX_MISS_SHARE", "MISS_WINDOW", "DEFAULT_HOST", "endpoint"]

#: Board address unless set: the loopback, where ``subjugator hil-serve`` listens by default.
DEFAULT_HOST = "127.0.0.1"
#: Linux's IP_RECVERR and IPV6_RECVERR (Python names neither): an unconnected
#: UDP socket reports ICMP errors ("port unreachable": nobody listens) only
#: with them; the proxy uses the errors in its message when the board is absent.
RECVERR_OPTIONS = {socket.AF_INET: (socket.IPPROTO_IP, 11), socket.AF_INET6: (socket.IPPROTO_IPV6, 25)}


class SubjugatorHILProxy(RemoteControllerProxy):
    """The controller interface, answered by a remote board over UDP."""

    description = ("Hardware-in-the-loop proxy of the controller role: sends the controller's "
                   "inputs over UDP (docs/hil_protocol.md) and outputs the board's motor forces.")
    received = "datagram"
    rejected_meaning = ("number of datagrams refused: from another address than the board's, bad length, magic, "
                        "version, type or count, a time or value that is NaN or infinite, a sequence never sent, "
                        "or the current sequence with another time")

    def __init__(self, **kwargs) -> None:
        self._socket: socket.socket | None = None
        self._board: tuple = ()               # the board's socket address, as getaddrinfo gives it
        self._icmp_errors = False             # RECVERR_OPTIONS set on the socket
        super().__init__(**kwargs)

    def declare_transport(self) -> None:
        self.host = DEFAULT_HOST
        self.register_variable(String("host", description="host name or address of the board",
                                      causality=Fmi2Causality.parameter,
                                      variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact))
        self.declare_integer("port", DEFAULT_PORT, "UDP port of the board", minimum=1)

    def check_transport(self) -> None:
        if self.port > 65535:
            raise ModelError(f"parameter port = {self.port} must be <= 65535")

    def absent_hint(self) -> str:
        return f"Is the board (or `subjugator hil-serve --port {self.port}`) running there?"

    def address_text(self) -> str:
        return f"udp://{self.host}:{self.port}"

    def close(self) -> None:
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def open(self) -> None:
        try:
            found = socket.getaddrinfo(self.host, self.port, type=socket.SOCK_DGRAM)
            # IPv4 first: "localhost" often resolves to ::1 first, boards listen on IPv4.
            family, kind, protocol, _, address = min(found, key=lambda a: a[0] != socket.AF_INET)
        except (OSError, UnicodeError) as error:
            raise ModelError(f"parameter host = {self.host!r}: cannot resolve it ({error})") from None
        self._board = address
        try:
            # Not connected: a connected socket would receive only from the
            # board's port, and drop a reply sent from another of its sockets
            # unseen.  It is bound to the local address that routes to the
            # board (a connected probe asks the kernel; nothing is sent), so
            # that only datagrams sent to that address reach it.
            with socket.socket(family, kind, protocol) as probe:
                probe.connect(address)
                local = probe.getsockname()
            self._socket = socket.socket(family, kind, protocol)
            self._socket.bind((local[0], 0, *local[2:]))
        except OSError as error:
            raise ModelError(f"parameter host = {self.host!r}: cannot reach {self.address_text()} "
                             f"({error})") from None
        if sys.platform.startswith("linux") and family in RECVERR_OPTIONS:
            try:
                self._socket.setsockopt(*RECVERR_OPTIONS[family], 1)
                self._icmp_errors = True
            except OSError:
                pass

    def _send(self, datagram: bytes) -> bool:
        for _ in range(2):    # a pending ICMP error from an earlier datagram fails one send
            try:
                self._socket.sendto(datagram, self._board)
                return True
            except OSError as error:
                self._socket_error(error)
        return False

    def _socket_error(self, error: OSError) -> None:
        """Keep an ICMP error (e.g. connection refused: nobody listens yet) for the messages,
        and empty the error queue, which would otherwise take the receive buffer's room."""
        self._last_error = error
        if self._icmp_errors:
            self._socket.settimeout(0.0)
            try:
                while True:
                    self._socket.recvmsg(1, 1024, socket.MSG_ERRQUEUE)
            except OSError:          # BlockingIOError: the queue is empty
                pass

    def exchange(self, sequence: int, time: float, timeout: float) -> list[float] | None:
        give_up = clock.perf_counter() + timeout
        if not self._send(encode_request(sequence, time, self._real[self._request])):
            return None
        board_host = self._board[0]
        while (remaining := give_up - clock.perf_counter()) > 0.0:
            self._socket.settimeout(remaining)
            try:
                # Longer datagrams arrive cut, and fail the length check.
                datagram, sender = self._socket.recvfrom(REPLY_SIZE + 1)
            except socket.timeout:
                return None
            except OSError as error:
                self._socket_error(error)
                continue
            if sender[0] != board_host:
                self.reject(f"source address {sender[0]} is not the board's {board_host}", endpoint(sender), time)
                continue
            try:
                return list(check_reply(datagram, sequence, time))
            except LateReply:
                self.count_late()
            except ProtocolError as why:
                self.reject(why, endpoint(sender), time)
        return None


def endpoint(address: tuple) -> str:
    """A socket address as udp://HOST:PORT (an IPv6 host in brackets)."""
    host, port = address[0], address[1]
    return f"udp://[{host}]:{port}" if ":" in host else f"udp://{host}:{port}"

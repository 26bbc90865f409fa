"""Controller FMU that stands for a controller running elsewhere (hardware in the loop).

It has the controller role's interface (ControllerPorts), so it replaces the
sliding-mode FMU by a change of source in the system file.  Each step it
sends the 30 inputs to the board over UDP (docs/hil_protocol.md) and waits,
until a wall-clock deadline, for the reply that carries the six motor
forces and s.  A reply is taken from any UDP port of the board's address.
A datagram that is malformed, of another version, from another address or
answers no request sent is rejected: counted, and logged with the reason and
the sender (the first few, then at most once a second).  A valid reply to an
earlier request (late: its step has already missed) is dropped and counted
apart.  A missed deadline applies the fallback (hold the last command or zero
thrust), is counted and logged.  The proxy never blocks longer than the
deadline; a step fails (fmi2Discard, the reason logged as an error) only
when more than ``max_miss_share`` of the last ``miss_window`` steps missed,
because the run then shows the fallback rather than the board.  If no board
answers at initialisation, initialisation fails with a message saying where
it looked.
"""
from __future__ import annotations

import socket
import sys
import time as clock
from collections import deque

from pythonfmu import Fmi2Causality, Fmi2Variability, String
from pythonfmu.enums import Fmi2Initial, Fmi2Status

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.hil_protocol import (DEFAULT_PORT, REPLY_NAMES, REPLY_SIZE, REQUEST_NAMES,
                                   LateReply, ProtocolError, check_reply, encode_request)
from ..common.scenario import PAPER_EXPERIMENT
from .controller_fmu import ControllerPorts

#: Board address unless set: the loopback, where ``subjugator hil-serve`` listens by default.
DEFAULT_HOST = "127.0.0.1"
#: Wall-clock time a step waits for its reply, s: half the paper's 10 ms
#: communication step, which leaves the other half to the rest of the loop
#: when the run is paced to real time.
DEADLINE = 0.005
#: Wall-clock time initialisation waits for the board's first reply, s:
#: long enough for a board on a local network to answer, short enough for
#: a user to learn at once that nothing listens.
INIT_TIMEOUT = 2.0
#: Interval between repeats of the initial request while waiting for the board, s.
INIT_RESEND = 0.1
#: Fallback values of the ``fallback`` parameter.
HOLD_LAST, ZERO_THRUST = 0, 1
FALLBACK_NAMES = {HOLD_LAST: "hold last command", ZERO_THRUST: "zero thrust"}
#: Share of the last MISS_WINDOW steps that may miss before the run fails
#: (the ``max_miss_share`` parameter's default).  A few isolated misses in a
#: second change nothing visible: the fallback holds a command that is at
#: most a few steps old, against the vehicle's closed-loop time constants of
#: a second or more.  More than 5 of 100, e.g. a board that has stopped, and
#: the trajectory is the fallback's, not the board's: the run is then no
#: hardware-in-the-loop result, and it fails rather than end "ok".
MAX_MISS_SHARE = 0.05
#: Steps over which the share is counted (the ``miss_window`` parameter's
#: default): 1 s at the paper's 10 ms step, so that a dead board fails the
#: run within a few steps and not after a share of the whole run.
MISS_WINDOW = 100
#: Rejections logged one by one; later ones at most once per REJECTION_LOG_INTERVAL
#: of wall-clock time, with the number left unlogged in between.
REJECTIONS_LOGGED = 5
REJECTION_LOG_INTERVAL = 1.0
#: Linux's IP_RECVERR and IPV6_RECVERR (Python names neither): an unconnected
#: UDP socket reports ICMP errors ("port unreachable": nobody listens) only
#: with them; the proxy uses the errors in its message when the board is absent.
RECVERR_OPTIONS = {socket.AF_INET: (socket.IPPROTO_IP, 11), socket.AF_INET6: (socket.IPPROTO_IPV6, 25)}


class SubjugatorHILProxy(SubjugatorSlave):
    """The controller interface, answered by a remote board over UDP."""

    component = "controller"
    initial_outputs_use_inputs = True      # setup() exchanges the inputs with the board
    description = ("Hardware-in-the-loop proxy of the controller role: sends the controller's "
                   "inputs over UDP (docs/hil_protocol.md) and outputs the board's motor forces.")
    default_experiment = PAPER_EXPERIMENT
    #: No FMU state: the board on the other end cannot be rolled back with it.
    supports_fmu_state = False

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.ports = ControllerPorts(self)
        self.counters = self.declare(
            "output", ["missed_deadlines", "rejected_replies", "late_replies", "round_trip_s"],
            [None] * 4, ["1", "1", "1", "s"],
            ["number of steps whose reply did not arrive within the deadline (fallback applied)",
             "number of datagrams refused: from another address than the board's, bad length, magic, "
             "version, type or count, a time or value that is NaN or infinite, a sequence never sent, "
             "or the current sequence with another time",
             "number of valid replies to an earlier request (after its deadline, or a repeat), dropped unused",
             "wall-clock time from request to accepted reply in the last step (the wait, if missed)"])
        self.timing = self.declare(
            "parameter", ["deadline", "init_timeout"], [DEADLINE, INIT_TIMEOUT], "s",
            ["wall-clock time a step waits for the board's reply",
             "wall-clock time initialisation waits for the board's first reply"],
            minimum=0.0, exclusive=True)
        self.host = DEFAULT_HOST
        self.register_variable(String("host", description="host name or address of the board",
                                      causality=Fmi2Causality.parameter,
                                      variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact))
        self.declare_integer("port", DEFAULT_PORT, "UDP port of the board", minimum=1)
        self.declare_integer("fallback", HOLD_LAST,
                             "action on a missed deadline: 0 = hold the last command, 1 = zero thrust")
        self.miss_limit = self.declare(
            "parameter", ["max_miss_share"], [MAX_MISS_SHARE], "1",
            ["largest share of the last miss_window steps that may miss their deadline; beyond it "
             "the step fails (fmi2Discard), and the run with it (0: any miss fails, 1: never)"],
            minimum=0.0)
        self.declare_integer("miss_window", MISS_WINDOW,
                             "number of most recent steps over which max_miss_share is counted", minimum=1)
        ports = self.ports
        self._request = slice(ports.pose_reference.start, ports.state.stop)
        self._reply = slice(ports.forces.start, ports.surface.stop)
        names = (ports.pose_reference.names + ports.rate_reference.names
                 + ports.acceleration_reference.names + ports.state.names)
        if names != REQUEST_NAMES or ports.forces.names + ports.surface.names != REPLY_NAMES:
            raise ModelError("controller: the wire protocol's value order differs from ControllerPorts")
        self._socket: socket.socket | None = None
        self._board: tuple = ()               # the board's socket address, as getaddrinfo gives it
        self._icmp_errors = False             # RECVERR_OPTIONS set on the socket
        self._start_time = 0.0
        self._sequence = 0
        self._missed = self._rejected = self._late = 0
        self._missing_since: float | None = None
        self._last_error: OSError | None = None
        self._recent: deque[bool] = deque()   # missed or not, per step, the last miss_window
        self._recent_missed = 0
        self._unlogged_rejections = 0
        self._rejection_logged_at = -REJECTION_LOG_INTERVAL

    # ---------------------------------------------------------------- lifecycle
    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self._start_time = float(start_time)

    def setup(self) -> None:
        if self.port > 65535:
            raise ModelError(f"parameter port = {self.port} must be <= 65535")
        if self.fallback not in FALLBACK_NAMES:
            raise ModelError(f"parameter fallback = {self.fallback} must be 0 (hold last command) "
                             f"or 1 (zero thrust)")
        self.deadline, self.init_timeout = (float(v) for v in self.timing.get())
        self.max_miss_share = float(self.miss_limit.get()[0])
        if self.max_miss_share > 1.0:
            raise ModelError(f"parameter max_miss_share = {self.max_miss_share!r} must be <= 1 "
                             f"(1: never fail on misses)")
        self._recent = deque(maxlen=self.miss_window)
        self._open()
        self._initial_exchange()

    def terminate(self) -> None:
        if self._missed or self._rejected or self._late:
            self.log(f"controller: {self._missed} missed deadlines, {self._late} late replies and "
                     f"{self._rejected} rejected datagrams with the board at {self._address_text()} "
                     f"in this run", Fmi2Status.warning)
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def step(self, current_time: float, step_size: float) -> None:
        self._sequence += 1
        started = clock.perf_counter()
        values = self._exchange(self._sequence, current_time, self.deadline)
        waited = clock.perf_counter() - started
        if values is None:
            self._miss(current_time)
        else:
            if self._missing_since is not None:
                self.log(f"controller at t = {current_time:.6g} s: replies resumed after missing "
                         f"since t = {self._missing_since:.6g} s ({self._missed} missed, "
                         f"{self._late} late replies dropped in all)", Fmi2Status.warning)
                self._missing_since = None
            self._real[self._reply] = values
        self.counters.set((self._missed, self._rejected, self._late, waited))
        self._count_recent(values is None)

    def _count_recent(self, missed: bool) -> None:
        """Fail the step when more than max_miss_share of the last miss_window steps missed."""
        recent = self._recent
        if len(recent) == recent.maxlen:
            self._recent_missed -= recent[0]        # append() drops it
        recent.append(missed)
        self._recent_missed += missed
        if self._recent_missed > self.max_miss_share * self.miss_window:
            share = self._recent_missed / self.miss_window
            raise ModelError(
                f"miss share {share:g} of the last {self.miss_window} steps > max_miss_share = "
                f"{self.max_miss_share:g}: {self._recent_missed} of them had no valid reply from "
                f"{self._address_text()} within deadline = {self.deadline:g} s (missing since "
                f"t = {self._missing_since:.6g} s; {self._missed} missed in all), so the run shows "
                f"the fallback, not the board (raise deadline, or max_miss_share up to 1, to accept it)")

    # ----------------------------------------------------------------- network
    def _address_text(self) -> str:
        return f"udp://{self.host}:{self.port}"

    def _open(self) -> None:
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
            raise ModelError(f"parameter host = {self.host!r}: cannot reach {self._address_text()} "
                             f"({error})") from None
        if sys.platform.startswith("linux") and family in RECVERR_OPTIONS:
            try:
                self._socket.setsockopt(*RECVERR_OPTIONS[family], 1)
                self._icmp_errors = True
            except OSError:
                pass

    def _initial_exchange(self) -> None:
        """Request 0 at the start time: proves the board is there and sets the initial outputs."""
        give_up = clock.perf_counter() + self.init_timeout
        sent = 0
        while (remaining := give_up - clock.perf_counter()) > 0.0:
            sent += 1
            values = self._exchange(0, self._start_time, min(INIT_RESEND, remaining))
            if values is not None:
                self._real[self._reply] = values
                self.counters.set((0, self._rejected, self._late, 0.0))
                return
        why = f"; last error: {self._last_error}" if self._last_error else ""
        raise ModelError(
            f"no reply from the board at {self._address_text()} within init_timeout = "
            f"{self.init_timeout:g} s ({sent} requests sent, {self._rejected} invalid replies{why}). "
            f"Is the board (or `subjugator hil-serve --port {self.port}`) running there?")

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

    def _exchange(self, sequence: int, time: float, timeout: float) -> list[float] | None:
        """Send request ``sequence`` and return the values of its reply, or None at the deadline."""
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
                self._reject(f"source address {sender[0]} is not the board's {board_host}", sender, time)
                continue
            try:
                return list(check_reply(datagram, sequence, time))
            except LateReply:
                self._late += 1
            except ProtocolError as why:
                self._reject(why, sender, time)
        return None

    # --------------------------------------------------------------- accounting
    def _reject(self, why: ProtocolError | str, sender: tuple, time: float) -> None:
        """Count a refused datagram; log it with its reason and sender, rate-limited."""
        self._rejected += 1
        self._unlogged_rejections += 1
        now = clock.perf_counter()
        if self._rejected > REJECTIONS_LOGGED and now - self._rejection_logged_at < REJECTION_LOG_INTERVAL:
            return
        if self._unlogged_rejections > 1:
            what = f"rejected {self._unlogged_rejections} datagrams since the last such message, the latest"
        else:
            what = "rejected a datagram"
        later = (f"; later ones are logged at most once every {REJECTION_LOG_INTERVAL:g} s"
                 if self._rejected == REJECTIONS_LOGGED else "")
        self.log(f"controller at t = {time:.6g} s: {what} from {endpoint(sender)}: {why}{later}",
                 Fmi2Status.warning)
        self._unlogged_rejections = 0
        self._rejection_logged_at = now

    def _miss(self, time: float) -> None:
        self._missed += 1
        if self.fallback == ZERO_THRUST:
            self.ports.forces.set([0.0] * len(self.ports.forces.names))
        if self._missing_since is None:
            self._missing_since = time
            self.log(f"controller at t = {time:.6g} s: no valid reply from {self._address_text()} "
                     f"within deadline = {self.deadline:g} s (request {self._sequence}); applying "
                     f"fallback '{FALLBACK_NAMES[self.fallback]}' until replies resume",
                     Fmi2Status.warning)


def endpoint(address: tuple) -> str:
    """A socket address as udp://HOST:PORT (an IPv6 host in brackets)."""
    host, port = address[0], address[1]
    return f"udp://[{host}]:{port}" if ":" in host else f"udp://{host}:{port}"

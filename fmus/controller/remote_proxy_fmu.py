"""The base of the controller FMUs whose law runs elsewhere (a board over UDP, a ROS 2
node over DDS): one step's request and reply under a wall-clock deadline, and what the
proxies share about it, whatever carries the messages.

Each step sends the controller's 30 inputs and waits, until the deadline, for the
reply that carries the six motor forces and s.  A missed deadline applies the fallback
(hold the last command or zero thrust), is counted and logged at the first miss of a
run of misses.  A received message that is malformed or answers no request sent is
rejected: counted, and logged with the reason and the sender (the first few, then at
most once a second).  A valid reply to an earlier request (late: its step has already
missed) is dropped and counted apart.  The proxy never blocks longer than the deadline;
a step fails (fmi2Discard, the reason logged as an error) only when more than
``max_miss_share`` of the last ``miss_window`` steps missed, because the run then shows
the fallback rather than the remote controller.  If nothing answers at initialisation,
initialisation fails with a message saying where it looked.  docs/hil_protocol.md
("Timing and deadlines") gives the reasons for the defaults.

A transport subclass declares its own parameters (:meth:`declare_transport`) and
supplies :meth:`open`, :meth:`close`, :meth:`exchange` and :meth:`address_text`.
"""
from __future__ import annotations

import time as clock
from abc import abstractmethod
from collections import deque

from pythonfmu.enums import Fmi2Status

from ..common.fmi_slave import ModelError, SubjugatorSlave
from ..common.hil_protocol import REPLY_NAMES, REQUEST_NAMES
from ..common.scenario import PAPER_EXPERIMENT
from .controller_fmu import ControllerPorts

#: Wall-clock time a step waits for its reply, s: half the paper's 10 ms
#: communication step, which leaves the other half to the rest of the loop
#: when the run is paced to real time.
DEADLINE = 0.005
#: Wall-clock time initialisation waits for the first reply, s: long enough for
#: a board on a local network to answer, short enough for a user to learn at
#: once that nothing listens.
INIT_TIMEOUT = 2.0
#: Interval between repeats of the initial request while waiting for the reply, s.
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


class RemoteControllerProxy(SubjugatorSlave):
    """The controller interface, answered by a controller elsewhere within a deadline."""

    component = "controller"
    initial_outputs_use_inputs = True      # setup() exchanges the inputs with the remote controller
    default_experiment = PAPER_EXPERIMENT
    #: No FMU state: the controller on the other end cannot be rolled back with it.
    supports_fmu_state = False
    #: What a received unit is called in the messages ("datagram", "message").
    received = "message"
    #: The meaning of ``rejected_replies``, in the transport's terms.
    rejected_meaning = "number of received messages refused"
    #: ``init_timeout``'s default, s.
    init_timeout_default = INIT_TIMEOUT

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.ports = ControllerPorts(self)
        self.counters = self.declare(
            "output", ["missed_deadlines", "rejected_replies", "late_replies", "round_trip_s"],
            [None] * 4, ["1", "1", "1", "s"],
            ["number of steps whose reply did not arrive within the deadline (fallback applied)",
             self.rejected_meaning,
             "number of valid replies to an earlier request (after its deadline, or a repeat), dropped unused",
             "wall-clock time from request to accepted reply in the last step (the wait, if missed)"])
        self.timing = self.declare(
            "parameter", ["deadline", "init_timeout"], [DEADLINE, self.init_timeout_default], "s",
            [f"wall-clock time a step waits for the {self.peer}'s reply",
             f"wall-clock time initialisation waits for the {self.peer}'s first reply"],
            minimum=0.0, exclusive=True)
        self.declare_transport()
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
            raise ModelError("controller: the request and reply value order differs from ControllerPorts")
        self._start_time = 0.0
        self._sequence = 0
        self._missed = self._rejected = self._late = 0
        self._missing_since: float | None = None
        self._last_error: Exception | None = None   # the transport's last error, for the messages
        self._recent: deque[bool] = deque()         # missed or not, per step, the last miss_window
        self._recent_missed = 0
        self._unlogged_rejections = 0
        self._rejection_logged_at = -REJECTION_LOG_INTERVAL

    #: The remote controller, as the messages name it.
    peer = "board"

    # ------------------------------------------------------------ the transport
    @abstractmethod
    def declare_transport(self) -> None:
        """Declare the transport's parameters (between the timing and the fallback)."""

    @abstractmethod
    def open(self) -> None:
        """Make the transport ready (ModelError naming the parameter if it cannot be)."""

    @abstractmethod
    def close(self) -> None:
        """Release the transport; called at terminate, also after a failed open."""

    @abstractmethod
    def exchange(self, sequence: int, time: float, timeout: float) -> list[float] | None:
        """Send request ``sequence`` (its inputs are self._real[self._request]) and return
        its reply's 12 values, or None when ``timeout`` s have passed.  Late replies and
        rejected messages met while waiting go to :meth:`count_late` and :meth:`reject`."""

    @abstractmethod
    def address_text(self) -> str:
        """Where the remote controller is, as the messages name it."""

    def absent_hint(self) -> str:
        """The sentence that ends the message when nothing answers at initialisation."""
        return f"Is the {self.peer} running there?"

    def check_transport(self) -> None:
        """Refuse the transport's parameter values (ModelError), before open()."""

    # ---------------------------------------------------------------- lifecycle
    def setup_experiment(self, start_time: float, stop_time, tolerance) -> None:
        self._start_time = float(start_time)

    def setup(self) -> None:
        self.check_transport()
        if self.fallback not in FALLBACK_NAMES:
            raise ModelError(f"parameter fallback = {self.fallback} must be 0 (hold last command) "
                             f"or 1 (zero thrust)")
        self.deadline, self.init_timeout = (float(v) for v in self.timing.get())
        self.max_miss_share = float(self.miss_limit.get()[0])
        if self.max_miss_share > 1.0:
            raise ModelError(f"parameter max_miss_share = {self.max_miss_share!r} must be <= 1 "
                             f"(1: never fail on misses)")
        self._recent = deque(maxlen=self.miss_window)
        self.open()
        self._initial_exchange()

    def terminate(self) -> None:
        if self._missed or self._rejected or self._late:
            self.log(f"controller: {self._missed} missed deadlines, {self._late} late replies and "
                     f"{self._rejected} rejected {self.received}s with the {self.peer} at "
                     f"{self.address_text()} in this run", Fmi2Status.warning)
        self.close()

    def step(self, current_time: float, step_size: float) -> None:
        self._sequence += 1
        started = clock.perf_counter()
        values = self.exchange(self._sequence, current_time, self.deadline)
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
                f"{self.address_text()} within deadline = {self.deadline:g} s (missing since "
                f"t = {self._missing_since:.6g} s; {self._missed} missed in all), so the run shows "
                f"the fallback, not the {self.peer} (raise deadline, or max_miss_share up to 1, to accept it)")

    def _initial_exchange(self) -> None:
        """Request 0 at the start time: proves the remote controller is there and sets the
        initial outputs."""
        give_up = clock.perf_counter() + self.init_timeout
        sent = 0
        while (remaining := give_up - clock.perf_counter()) > 0.0:
            sent += 1
            values = self.exchange(0, self._start_time, min(INIT_RESEND, remaining))
            if values is not None:
                self._real[self._reply] = values
                self.counters.set((0, self._rejected, self._late, 0.0))
                return
        why = f"; last error: {self._last_error}" if self._last_error else ""
        raise ModelError(
            f"no reply from the {self.peer} at {self.address_text()} within init_timeout = "
            f"{self.init_timeout:g} s ({sent} requests sent, {self._rejected} invalid replies{why}). "
            f"{self.absent_hint()}")

    # --------------------------------------------------------------- accounting
    def count_late(self) -> None:
        """A valid reply to an earlier request: dropped unused."""
        self._late += 1

    def reject(self, why: Exception | str, sender: str, time: float) -> None:
        """Count a refused message; log it with its reason and sender, rate-limited."""
        self._rejected += 1
        self._unlogged_rejections += 1
        now = clock.perf_counter()
        if self._rejected > REJECTIONS_LOGGED and now - self._rejection_logged_at < REJECTION_LOG_INTERVAL:
            return
        if self._unlogged_rejections > 1:
            what = (f"rejected {self._unlogged_rejections} {self.received}s since the last such message, "
                    f"the latest")
        else:
            what = f"rejected a {self.received}"
        later = (f"; later ones are logged at most once every {REJECTION_LOG_INTERVAL:g} s"
                 if self._rejected == REJECTIONS_LOGGED else "")
        self.log(f"controller at t = {time:.6g} s: {what} from {sender}: {why}{later}", Fmi2Status.warning)
        self._unlogged_rejections = 0
        self._rejection_logged_at = now

    def _miss(self, time: float) -> None:
        self._missed += 1
        if self.fallback == ZERO_THRUST:
            self.ports.forces.set([0.0] * len(self.ports.forces.names))
        if self._missing_since is None:
            self._missing_since = time
            self.log(f"controller at t = {time:.6g} s: no valid reply from {self.address_text()} "
                     f"within deadline = {self.deadline:g} s (request {self._sequence}); applying "
                     f"fallback '{FALLBACK_NAMES[self.fallback]}' until replies resume",
                     Fmi2Status.warning)

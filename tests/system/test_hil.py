"""Hardware in the loop on loopback: the proxy FMU, hil-serve, a C board, faults.

Every simulation runs in its own process (pythonfmu FMUs are loaded once
per process).  The FMUs are built into a directory of this module, so the
SMC FMU and hil-serve run the same sources.  The scenario is the paper's,
shortened to 20 s (the vehicle settles onto the circle in about 8 s).

The protocol's finer rules (where a reply may come from, late replies, a
stalled board, sequence numbers past 2**32) are checked on the proxy's slave
class driven step by step in this process (``Proxy``), against boards in
their own processes or threads: no FMU and no master in between, so that
each step's outcome can be seen.
"""
from __future__ import annotations

import json
import math
import random
import re
import shutil
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from subjugator.fmus.common import hil_protocol as wire
from subjugator.fmus.controller import remote_proxy_fmu
from subjugator.fmus.controller.hil_proxy_fmu import SubjugatorHILProxy
from subjugator.engine.pacing import WallClockPacer
from subjugator.external.hil_board import answer, default_controller
from subjugator.paths import PAPER_SYSTEM, REPO
from subjugator.process import subjugator_command
from helpers import FULL_RATE_CSV_RUN

PYTHON = sys.executable
STOP = 20.0          # s of simulated time in the comparison runs
STEP = 0.01          # s, the paper's communication step
COMPONENTS = {"guidance": "SubjugatorGuidance", "plant": "SubjugatorPlant", "estimator": "SubjugatorEKF"}
#: Wall-clock deadline in the exactness runs, s: generous, so that no step misses on a busy machine.
LENIENT_DEADLINE = 1.0
FORCES = [f"controller.{m}" for m in ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")]

#: Runs a system in-process and dumps its signals and the FMUs' log messages,
#: which `subjugator run` does not print.
RUNNER = """
import json, os, sys
from pathlib import Path
from subjugator.engine.cosimulation import CoSimulation
from subjugator.reports.files import write_timeseries
from subjugator.ssp import read_ssd
a = json.loads(sys.argv[1])
result = CoSimulation(read_ssd(a["system"]), stop_time=a["stop"], parameters=a["set"],
                      replacements={k: Path(v) for k, v in a["replace"].items()}).run()
write_timeseries(result, Path(a["csv"]))
with open(a["json"], "w") as handle:
    json.dump({"error": None if result.ok else str(result.error), "wall_time_s": result.wall_time_s,
               "messages": {n: [[m.status, m.text] for m in ms] for n, ms in result.messages.items()}},
              handle)
os._exit(0)   # pythonfmu may corrupt the heap while finalising at exit (tests/helpers.py)
"""


# ------------------------------------------------------------------ helpers
@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("hil_fmus")
    subprocess.run(subjugator_command("build", "--fmi", "2", "--out", str(out)), cwd=REPO,
                   check=True, capture_output=True, timeout=120)
    return out


def replacements(fmu_dir: Path, controller: str) -> dict[str, str]:
    paths = {name: str(fmu_dir / f"{model}.fmu") for name, model in COMPONENTS.items()}
    paths["controller"] = str(fmu_dir / f"{controller}.fmu")
    return paths


def subjugator_run(fmu_dir: Path, out: Path, controller: str, settings: list[str],
                   extra: list[str] = (), stop: float = STOP) -> subprocess.CompletedProcess:
    cmd = subjugator_command(*FULL_RATE_CSV_RUN, "--no-plots", "--out", str(out),
           "--stop-time", str(stop), *extra)
    for name, path in replacements(fmu_dir, controller).items():
        cmd += ["--replace", f"{name}={path}"]
    for setting in settings:
        cmd += ["--set", setting]
    return subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=120)


def start_runner(fmu_dir: Path, out: Path, settings: dict[str, str], stop: float) -> subprocess.Popen:
    out.mkdir(parents=True, exist_ok=True)
    spec = {"system": str(PAPER_SYSTEM), "stop": stop, "set": settings,
            "replace": replacements(fmu_dir, "SubjugatorHILProxy"),
            "csv": str(out / "timeseries.csv"), "json": str(out / "run.json")}
    return subprocess.Popen([PYTHON, "-c", RUNNER, json.dumps(spec)], cwd=REPO,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def read_csv(path: Path) -> dict[str, np.ndarray]:
    columns = path.read_text().split("\n", 1)[0].split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    return {name: data[:, i] for i, name in enumerate(columns)}


def start_board(cmd: list[str]) -> tuple[subprocess.Popen, int]:
    """Start a board process that prints 'listening on udp://HOST:PORT' first; return it and the port."""
    board = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = board.stdout.readline()
    assert "listening on udp://" in line, f"{cmd[0]} did not start: {line!r} {board.stderr.read()!r}"
    return board, int(line.rsplit(":", 1)[1])


def stop(process: subprocess.Popen) -> None:
    if process.poll() is None:
        process.send_signal(signal.SIGKILL)
    process.wait(timeout=10)


@pytest.fixture(scope="module")
def c_board(tmp_path_factory) -> Path:
    """tests/c/hil_board.c compiled with the system's C compiler, warnings as errors."""
    compiler = shutil.which("cc") or shutil.which("gcc")
    assert compiler, "a C compiler (cc or gcc) is needed to build tests/c/hil_board.c"
    binary = tmp_path_factory.mktemp("c_board") / "hil_board"
    subprocess.run([compiler, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-o", str(binary),
                    str(REPO / "tests" / "c" / "hil_board.c"), "-lm"], check=True, timeout=60)
    return binary


def board_command(kind: str, c_board: Path) -> list[str]:
    return subjugator_command("hil-serve", "--port", "0") if kind == "hil-serve" else [str(c_board), "0"]


class Proxy:
    """The proxy's slave class in this process, initialised against a board and stepped by hand."""

    def __init__(self, port: int, **parameters: float) -> None:
        self.slave = SubjugatorHILProxy(instance_name="controller")
        self.variables = {v.name: v for v in self.slave.vars.values()}
        self.slave.port = port
        for name, value in parameters.items():
            if isinstance(getattr(self.slave, name, None), int):
                setattr(self.slave, name, int(value))
            else:
                self.slave.set_real([self.variables[name].value_reference], [float(value)])
        self.slave.setup_experiment(0.0, None, None)
        self.slave.enter_initialization_mode()
        self.slave.exit_initialization_mode()
        self.k = 0

    def value(self, name: str) -> float:
        return self.slave.get_real([self.variables[name].value_reference])[0]

    def step(self) -> bool:
        """One communication step; True if it got its reply (False: missed)."""
        missed = self.value("missed_deadlines")
        assert self.slave.do_step(self.k * STEP, STEP), self.messages("error")
        self.k += 1
        return self.value("missed_deadlines") == missed

    def messages(self, status: str = "warning") -> list[str]:
        return [m.msg for m in self.slave.log_queue if m.status.name == status]

    def close(self) -> None:
        self.slave.terminate()


class EchoBoard(threading.Thread):
    """A board in a thread that answers each request from ``reply_from`` (a second socket),
    and, when given, also sends a copy from ``copy_from`` before it; ``echo`` turns a
    request into its reply's bytes."""

    def __init__(self, reply_from: str | None = None, copy_from: str | None = None, echo=None) -> None:
        super().__init__(daemon=True)
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.settimeout(0.2)
        self.port = self.socket.getsockname()[1]
        self.senders = {}
        self.addresses = {"board": self.socket.getsockname()}
        for role, address in (("reply", reply_from), ("copy", copy_from)):
            if address is not None:
                sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                sender.bind((address, 0))
                self.senders[role] = sender
                self.addresses[role] = sender.getsockname()
        self.law = default_controller()
        self.echo = echo or (lambda request: answer(self.law, request))
        self.running = True
        self.start()

    def run(self) -> None:
        while self.running:
            try:
                request, client = self.socket.recvfrom(4096)
            except socket.timeout:
                continue
            reply = self.echo(request)
            if "copy" in self.senders:
                self.senders["copy"].sendto(reply, client)
            self.senders.get("reply", self.socket).sendto(reply, client)

    def close(self) -> None:
        self.running = False
        self.join(timeout=5)
        for sender in [self.socket, *self.senders.values()]:
            sender.close()


def position_error(series: dict[str, np.ndarray]) -> np.ndarray:
    return np.sqrt(sum((series[f"plant.{a}"] - series[f"guidance.{a}_d"]) ** 2 for a in "xyz"))


@pytest.fixture(scope="module")
def reference(fmu_dir: Path, tmp_path_factory) -> dict[str, np.ndarray]:
    """The in-process SMC FMU on the shortened paper scenario."""
    out = tmp_path_factory.mktemp("smc")
    done = subjugator_run(fmu_dir, out, "SubjugatorSMC", [])
    assert done.returncode == 0, done.stderr
    return read_csv(out / "timeseries.csv")


# ------------------------------------------------------------ wire protocol
def test_frame_layout_is_the_documented_one() -> None:
    """Byte offsets of docs/hil_protocol.md, checked on an encoded frame."""
    values = [float(i) + 0.5 for i in range(30)]
    frame = wire.encode_request(7, 1.25, values)
    assert len(frame) == wire.REQUEST_SIZE == 264
    assert frame[0:4] == b"SJHL" and frame[4] == 2 and frame[5] == wire.REQUEST
    assert struct.unpack_from("<H", frame, 6) == (30,)
    assert struct.unpack_from("<Q", frame, 8) == (7,)
    assert struct.unpack_from("<d", frame, 16) == (1.25,)
    assert struct.unpack_from("<30d", frame, 24) == tuple(values)
    reply = wire.encode_reply(7, 1.25, values[:12])
    assert len(reply) == wire.REPLY_SIZE == 120 and reply[5] == wire.REPLY
    assert wire.check_reply(reply, 7, 1.25) == tuple(values[:12])
    assert wire.REQUEST_NAMES[18:] == ("u", "v", "w", "p", "q", "r", "x", "y", "z", "roll", "pitch", "yaw")
    # Below 2**32 a version-2 frame is a version-1 frame (32-bit sequence, reserved 0) but for byte 4.
    version_1 = struct.pack("<IBBHIId30d", wire.MAGIC, 1, wire.REQUEST, 30, 7, 0, 1.25, *values)
    assert version_1[:4] + version_1[5:] == frame[:4] + frame[5:]
    # The documented example: the header of request 5, at t = 0.04 s.
    example = "53 4A 48 4C 02 01 1E 00 05 00 00 00 00 00 00 00 7B 14 AE 47 E1 7A A4 3F"
    assert wire.encode_request(5, 4 * STEP, [0.0] * 30)[:24].hex(" ").upper() == example
    # 64 bits: no wrap-around; a sequence past 2**32 keeps its high word.
    big = wire.encode_request(2 ** 32 + 5, 0.0, values)
    assert struct.unpack_from("<II", big, 8) == (5, 1)
    assert wire.decode(big, wire.REQUEST).sequence == 2 ** 32 + 5
    with pytest.raises(ValueError, match="outside"):
        wire.encode_request(2 ** 64, 0.0, values)


@pytest.mark.parametrize("mutate, reason", [
    (lambda b: b[:-1], "length"),
    (lambda b: b + b"\0", "length"),
    (lambda b: b"XJHL" + b[4:], "magic"),
    (lambda b: b[:4] + b"\x03" + b[5:], "version 3, expected 2"),
    (lambda b: b[:5] + b"\x01" + b[6:], "message type"),
    (lambda b: b[:6] + b"\x0b\x00" + b[8:], "value count"),
    (lambda b: b[:8] + struct.pack("<Q", 6) + b[16:], "answers an earlier request"),
    (lambda b: b[:8] + struct.pack("<Q", 8) + b[16:], "newer than the current request's 7: never sent"),
    (lambda b: b[:8] + struct.pack("<Q", 7 + 2 ** 32) + b[16:], "never sent"),
    (lambda b: b[:16] + struct.pack("<d", 1.26) + b[24:], "time"),
    (lambda b: b[:24] + struct.pack("<d", math.nan) + b[32:], "not finite"),
    (lambda b: b[:16] + struct.pack("<d", math.inf) + b[24:], "not finite"),
    (lambda b: b[:4] + b"\x01" + b[5:], "version 1, expected 2 \\(a version-1 peer"),
])
def test_bad_replies_are_refused_with_the_reason(mutate, reason: str) -> None:
    good = wire.encode_reply(7, 1.25, [1.0] * 12)
    with pytest.raises(wire.ProtocolError, match=reason):
        wire.check_reply(mutate(good), 7, 1.25)


def test_replies_are_ordered_by_plain_64_bit_comparison() -> None:
    """docs/hil_protocol.md, "Sequence numbers": no wrap-around, so older is smaller, also across 2**32."""
    for current in (1, 2 ** 32 - 1, 2 ** 32, 2 ** 32 + 1, 2 ** 63, 2 ** 64 - 1):
        time = 0.5
        assert wire.check_reply(wire.encode_reply(current, time, [0.0] * 12), current, time)
        with pytest.raises(wire.LateReply):
            wire.check_reply(wire.encode_reply(current - 1, time, [0.0] * 12), current, time)
        if current < 2 ** 64 - 1:
            with pytest.raises(wire.ProtocolError, match="never sent") as refused:
                wire.check_reply(wire.encode_reply(current + 1, time, [0.0] * 12), current, time)
            assert not isinstance(refused.value, wire.LateReply)
    # A 32-bit echo of request 2**32 + 1 reads as request 1: late, never taken for the current one.
    truncated = wire.encode_reply(1, 0.5, [0.0] * 12)
    with pytest.raises(wire.LateReply):
        wire.check_reply(truncated, 2 ** 32 + 1, 0.5)


def test_pacer_holds_steps_to_the_wall_clock() -> None:
    """At factor 10, 20 steps of 10 ms take at least 19 ms of wall time (the first starts at once)."""
    pacer = WallClockPacer(10.0)
    pacer.started(SimpleNamespace(step_size=STEP, steps=20, start_time=0.0))
    begin = time.perf_counter()
    for k in range(20):
        pacer.step_starting(k, k * STEP)
    assert time.perf_counter() - begin >= 19 * STEP / 10.0
    lateness = pacer.lateness_s
    assert min(lateness) >= 0.0
    summary = pacer.summary()
    assert summary["overruns"] == sum(1 for late in lateness if late > STEP / 10.0)
    assert summary["lateness_max_s"] == max(lateness)
    with pytest.raises(ValueError, match="positive"):
        WallClockPacer(0.0)


def exchange(port: int, datagrams: list[bytes], wait: float = 0.5) -> list[bytes]:
    """Send datagrams to a board on loopback and collect what comes back within ``wait`` s."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as client:
        client.connect(("127.0.0.1", port))
        for datagram in datagrams:
            client.send(datagram)
        client.settimeout(wait)
        replies = []
        try:
            while True:
                replies.append(client.recv(4096))
        except (TimeoutError, ConnectionError):
            return replies


@pytest.mark.parametrize("kind", ["hil-serve", "C"])
def test_a_board_answers_only_the_newest_queued_request(kind: str, c_board: Path) -> None:
    """docs/hil_protocol.md, "Answer the newest": requests queued while the board was stopped
    get one reply, to the greatest sequence number of each sender."""
    board, port = start_board(board_command(kind, c_board))
    try:
        exchange(port, [wire.encode_request(0, 0.0, [0.0] * 30)])        # the board is up and reading
        board.send_signal(signal.SIGSTOP)
        sequences = [2 ** 32 - 2, 2 ** 32 - 1, 2 ** 32, 2 ** 32 + 1]
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as a, \
                socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as b:
            for client in (a, b):
                client.connect(("127.0.0.1", port))
                client.settimeout(0.5)
            b.send(wire.encode_request(7, 7 * STEP, [0.0] * 30))      # another simulation: answered too
            for sequence in sequences:
                a.send(wire.encode_request(sequence, sequence * STEP, [0.0] * 30))
            a.send(wire.encode_request(3, 3 * STEP, [0.0] * 30))      # older than those queued: skipped
            board.send_signal(signal.SIGCONT)
            replies = {name: [] for name in "ab"}
            for name, client in (("a", a), ("b", b)):
                try:
                    while True:
                        replies[name].append(wire.decode(client.recv(4096), wire.REPLY))
                except TimeoutError:
                    pass
    finally:
        board.send_signal(signal.SIGCONT)
        stop(board)
    assert [(f.sequence, f.time) for f in replies["a"]] == [(2 ** 32 + 1, (2 ** 32 + 1) * STEP)]
    assert [f.sequence for f in replies["b"]] == [7]


def test_hil_serve_answers_requests_and_drops_malformed_ones() -> None:
    board, port = start_board(subjugator_command("hil-serve", "--port", "0"))
    try:
        request = wire.encode_request(3, 0.03, [0.5] * 30)
        replies = exchange(port, [b"junk", request[:-8], wire.encode_reply(3, 0.03, [0.0] * 12), request])
    finally:
        stop(board)
    assert len(replies) == 1
    assert wire.check_reply(replies[0], 3, 0.03) == wire.decode(answer(default_controller(), request),
                                                                wire.REPLY).values
    assert "rejected a datagram" in board.stderr.read()


# ---------------------------------------------------------------- acceptance
def test_proxy_with_hil_serve_reproduces_the_smc_fmu(fmu_dir, reference, tmp_path) -> None:
    board, port = start_board(subjugator_command("hil-serve", "--port", "0"))
    try:
        done = subjugator_run(fmu_dir, tmp_path, "SubjugatorHILProxy",
                              [f"controller.port={port}", f"controller.deadline={LENIENT_DEADLINE}"])
    finally:
        stop(board)
    assert done.returncode == 0, done.stderr
    proxied = read_csv(tmp_path / "timeseries.csv")
    assert proxied["controller.missed_deadlines"][-1] == 0
    assert proxied["controller.rejected_replies"][-1] == 0
    assert len(proxied["time"]) == len(reference["time"]) == int(STOP / STEP) + 1
    for column in reference:
        np.testing.assert_allclose(proxied[column], reference[column], rtol=0.0, atol=1e-9,
                                   err_msg=column)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["controller.missed_deadlines"] == 0 and metrics["controller.rejected_replies"] == 0


def test_killing_hil_serve_mid_run_applies_the_fallback(fmu_dir, tmp_path) -> None:
    """With max_miss_share = 1 the run goes on after the board has died, on the fallback."""
    board, port = start_board(subjugator_command("hil-serve", "--port", "0",
                               "--report-every", "50"))
    runner = start_runner(fmu_dir, tmp_path, {"controller.port": str(port), "controller.deadline": "0.02",
                                              "controller.fallback": "1", "controller.max_miss_share": "1"},
                          stop=3.0)
    try:
        assert "served 50 requests" in board.stdout.readline()
    finally:
        stop(board)                       # SIGKILL: the board dies without a word
    _, errors = runner.communicate(timeout=120)
    assert runner.returncode == 0, errors
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["error"] is None
    series = read_csv(tmp_path / "timeseries.csv")
    assert series["time"][-1] == pytest.approx(3.0)
    missed = series["controller.missed_deadlines"]
    increments = np.diff(missed)
    assert set(increments) <= {0.0, 1.0}
    answered = np.nonzero(increments == 0)[0] + 1        # rows whose step got its reply
    assert len(answered) > 0, "the board answered before it was killed"
    last = int(answered[-1])
    assert last < len(missed) - 100, "the board was killed well before the end"
    # After the last reply every step misses (nobody answers); every miss (a
    # busy machine may add a few before the kill) has zero thrust.
    assert np.all(increments[last:] == 1.0)
    for column in FORCES:
        assert np.all(series[column][1:][increments == 1.0] == 0.0), column
        assert np.any(series[column][answered] != 0.0), column
    warnings = [text for status, text in run["messages"]["controller"] if status == "warning"]
    assert any("no valid reply" in text and "zero thrust" in text for text in warnings), warnings


def test_a_dead_board_fails_the_run_with_one_line_and_keeps_the_rows(fmu_dir, tmp_path) -> None:
    """More than max_miss_share (default 0.05) of the last miss_window (100) steps missed:
    fmi2Discard, `subjugator run` exits 1 with one line naming the proxy and the share."""
    board, port = start_board(subjugator_command("hil-serve", "--port", "0", "--report-every", "50"))
    try:
        run = subprocess.Popen(
            subjugator_command(*FULL_RATE_CSV_RUN, "--no-plots", "--out", str(tmp_path), "--stop-time", "20",
                               *[x for name, path in replacements(fmu_dir, "SubjugatorHILProxy").items()
                                 for x in ("--replace", f"{name}={path}")],
                               "--set", f"controller.port={port}", "--set", "controller.deadline=0.02"),
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert "served 50 requests" in board.stdout.readline()
    finally:
        stop(board)                        # SIGKILL after 50 replies: 1950 steps to go
    _, errors = run.communicate(timeout=120)
    assert run.returncode == 1, errors
    last = errors.strip().splitlines()[-1]
    assert last.startswith("subjugator run: failed: controller: fmi2DoStep at t = "), last
    assert "returned discard: controller at t = " in last
    assert "miss share 0.06 of the last 100 steps > max_miss_share = 0.05: 6 of them had no valid " \
           f"reply from udp://127.0.0.1:{port} within deadline = 0.02 s" in last, last
    series = read_csv(tmp_path / "timeseries.csv")
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "failed" and "max_miss_share" in metrics["error"]
    assert f"; {metrics['steps']} steps run, {metrics['steps'] + 1} rows kept in {tmp_path / 'timeseries.csv'} " \
           "(every step)" in last
    assert len(series["time"]) == metrics["steps"] + 1 and 50 <= metrics["steps"] < 2000 - 100
    assert series["controller.missed_deadlines"][-1] == metrics["controller.missed_deadlines"] >= 5
    log = (tmp_path / "fmu_log.txt").read_text()
    assert "controller\terror\tlogStatusError\tcontroller at t = " in log


# ------------------------------------------------ the proxy's rules, step by step
def test_a_reply_from_another_port_of_the_board_is_accepted() -> None:
    board = EchoBoard(reply_from="127.0.0.1")
    try:
        proxy = Proxy(board.port, deadline=0.2)
        answered = [proxy.step() for _ in range(20)]
        counts = [proxy.value(n) for n in ("missed_deadlines", "rejected_replies", "late_replies")]
        proxy.close()
    finally:
        board.close()
    assert board.addresses["reply"][1] != board.port
    assert all(answered) and counts == [0, 0, 0], (answered, counts, proxy.messages())


def test_a_datagram_from_another_address_is_rejected_with_its_reason_rate_limited(monkeypatch) -> None:
    """The board answers from 127.0.0.1 and a copy comes from 127.0.0.2 first: the copy is
    refused and logged naming the sender, the first five, then at most once per interval."""
    monkeypatch.setattr(remote_proxy_fmu, "REJECTION_LOG_INTERVAL", 0.05)
    board = EchoBoard(copy_from="127.0.0.2")
    try:
        proxy = Proxy(board.port, deadline=0.2)
        answered = []
        for _ in range(30):
            answered.append(proxy.step())
            time.sleep(0.01)
        rejected = proxy.value("rejected_replies")
        proxy.close()
    finally:
        board.close()
    assert all(answered) and proxy.value("missed_deadlines") == 0
    assert 30 <= rejected <= 31          # 31 with the copy of request 0; the last copy may wait unread
    warnings = [m for m in proxy.messages() if m.startswith("controller at t = ") and "rejected" in m]
    copy = f"udp://127.0.0.2:{board.addresses['copy'][1]}"
    assert warnings[0].endswith(f"rejected a datagram from {copy}: source address 127.0.0.2 is not "
                                f"the board's 127.0.0.1"), warnings[0]
    assert warnings[4].endswith("; later ones are logged at most once every 0.05 s")
    assert 6 < len(warnings) < rejected, warnings
    # Each later message counts the datagrams since the one before; together they cover all but
    # those rejected after the last message.
    covered = 0
    for message in warnings:
        many = re.search(r"rejected (\d+) datagrams since the last such message, the latest from ", message)
        assert many or "rejected a datagram from " in message, message
        assert f"{copy}: source address 127.0.0.2 is not the board's 127.0.0.1" in message, message
        covered += int(many.group(1)) if many else 1
    assert rejected - 5 <= covered <= rejected, (covered, rejected)


@pytest.mark.parametrize("kind", ["hil-serve", "C"])
def test_a_board_that_stalls_20_ms_and_answers_the_newest_recovers_at_once(kind: str, c_board: Path) -> None:
    """The issue's case: the default 5 ms deadline, a 20 ms stall (SIGSTOP, SIGCONT).  The
    steps of the stall miss; the first step that starts after the board resumed gets its
    reply (the step waiting when the board woke may get it too: its request is the newest);
    no reply is rejected, and at most one is late (the reply to the newest request of the
    stall, if that step's wait had just ended)."""
    board, port = start_board(board_command(kind, c_board))
    resume = []          # wall time just before and just after SIGCONT

    def wake() -> None:
        resume.append(time.perf_counter())
        board.send_signal(signal.SIGCONT)
        resume.append(time.perf_counter())

    stall = threading.Timer(0.020, wake)
    steps = []           # (started, answered, late replies so far)
    try:
        proxy = Proxy(port)
        for k in range(60):
            if k == 20:
                board.send_signal(signal.SIGSTOP)
                stall.start()
            steps.append((time.perf_counter(), proxy.step(), proxy.value("late_replies")))
        rejected = proxy.value("rejected_replies")
        proxy.close()
    finally:
        stall.cancel()
        board.send_signal(signal.SIGCONT)
        stop(board)
    assert rejected == 0, proxy.messages()
    before, after = resume
    stalled = [answered for started, answered, _ in steps[20:] if started < before]
    assert stalled.count(False) >= 2, stalled       # 20 ms / 5 ms: three or four misses
    first = next(k for k, (started, _, _) in enumerate(steps) if started >= after)
    assert steps[first][1], f"step {first}, the first after the stall, missed: {steps[18:first + 3]}"
    assert steps[first][2] - steps[19][2] <= 1, steps[18:first + 3]
    assert "replies resumed" in " ".join(proxy.messages())


@pytest.mark.parametrize("kind", ["hil-serve", "C", "32-bit echo"])
def test_sequence_numbers_cross_2_32_without_wrapping(kind: str, c_board: Path) -> None:
    """docs/hil_protocol.md, "Sequence numbers": 64 bits, no wrap-around.  Boards that echo
    all eight bytes go on across 2**32; one that echoes only the low 32 bits (a version-1
    habit) answers every request from 2**32 on with an older number: late, every step misses."""
    if kind == "32-bit echo":
        def low_32_bits(request: bytes) -> bytes:
            """A reply echoing bytes 8-11 and writing 0 over 12-15, as a version-1 board did."""
            frame = wire.decode(request, wire.REQUEST)
            return wire.encode_reply(frame.sequence % 2 ** 32, frame.time, [0.0] * 12)

        board = EchoBoard(echo=low_32_bits)
        port = board.port
    else:
        board, port = start_board(board_command(kind, c_board))
    try:
        proxy = Proxy(port, deadline=0.2, max_miss_share=1)
        proxy.slave._sequence = 2 ** 32 - 4      # the next request is 2**32 - 3
        answered = [proxy.step() for _ in range(8)]
        counts = [proxy.value(n) for n in ("missed_deadlines", "rejected_replies", "late_replies")]
        proxy.close()
    finally:
        board.close() if kind == "32-bit echo" else stop(board)
    if kind == "32-bit echo":
        assert answered == [True] * 3 + [False] * 5 and counts == [5, 0, 5], (answered, counts)
    else:
        assert all(answered) and counts == [0, 0, 0], (answered, counts, proxy.messages())


class AdversarialBoard(threading.Thread):
    """Answers each request with junk and a replay of its previous reply first, then the right
    reply; only junk and the replay on JUNK_ONLY steps."""

    JUNK_ONLY = set(range(300, 310))

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.socket = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.socket.bind(("127.0.0.1", 0))
        self.socket.settimeout(0.2)
        self.port = self.socket.getsockname()[1]
        self.law = default_controller()
        self.junk_sent = self.replays_sent = 0
        self.running = True
        self.random = random.Random(5)

    def junk(self, good: bytes) -> list[bytes]:
        rng = self.random
        sequence, = struct.unpack_from("<Q", good, 8)
        bad = [bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 300))),   # garbage
               good[:rng.randint(0, len(good) - 1)],                             # truncated
               good + b"\x00",                                                   # too long
               struct.pack("<I", wire.MAGIC ^ 1) + good[4:],                     # wrong magic
               good[:4] + b"\x01" + good[5:],                                    # wrong version
               good[:8] + struct.pack("<Q", sequence + 1) + good[16:],           # from the future
               good[:24] + struct.pack("<d", math.inf) + good[32:]]              # not finite
        return bad

    def run(self) -> None:
        previous = None
        while self.running:
            try:
                request, sender = self.socket.recvfrom(4096)
            except socket.timeout:
                continue
            good = answer(self.law, request)
            sequence, = struct.unpack_from("<Q", request, 8)
            for datagram in self.junk(good):
                self.socket.sendto(datagram, sender)
                self.junk_sent += 1
            if previous is not None:                   # replayed: a valid reply, but late
                self.socket.sendto(previous, sender)
                self.replays_sent += 1
            if sequence not in self.JUNK_ONLY:
                self.socket.sendto(good, sender)
            previous = good


def test_garbage_truncated_and_replayed_replies_are_rejected(fmu_dir, reference, tmp_path) -> None:
    board = AdversarialBoard()
    board.start()
    try:
        # Ten junk-only steps in a row are ten misses in 100 steps: max_miss_share 0.1 lets them pass.
        runner = start_runner(fmu_dir, tmp_path, {"controller.port": str(board.port),
                                                  "controller.deadline": "0.25",
                                                  "controller.max_miss_share": "0.1"}, stop=12.0)
        _, errors = runner.communicate(timeout=120)
    finally:
        board.running = False
        board.join(timeout=5)
    assert runner.returncode == 0, errors
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["error"] is None
    series = read_csv(tmp_path / "timeseries.csv")
    rejected, missed = series["controller.rejected_replies"], series["controller.missed_deadlines"]
    assert rejected[-1] == board.junk_sent > 7 * 1200
    # A replayed reply is a valid frame of an earlier request: late, dropped, not a rejection.
    assert series["controller.late_replies"][-1] == board.replays_sent > 1100
    assert missed[-1] == len(AdversarialBoard.JUNK_ONLY)
    # Junk was never used: up to the first junk-only step the run is the in-process SMC's.
    first = min(AdversarialBoard.JUNK_ONLY)        # request k answers step k - 1, row k
    for column in ("plant.x", "plant.y", "plant.z", "plant.yaw", *FORCES):
        np.testing.assert_allclose(series[column][:first], reference[column][:first], rtol=0, atol=1e-9)
    # Junk-only steps hold the last command (fallback 0).
    for k in sorted(AdversarialBoard.JUNK_ONLY):
        for column in FORCES:
            assert series[column][k] == series[column][k - 1], (column, k)
    # The loop stays stable and reaches the circle as the in-process run does.
    error, reference_error = position_error(series), position_error(reference)
    assert error[-1] < 0.3 and abs(error[-1] - reference_error[len(error) - 1]) < 0.05
    warnings = [text for status, text in run["messages"]["controller"] if status == "warning"]
    assert any("rejected a datagram" in text for text in warnings), warnings
    # Rate-limited: the first five one by one, then at most one a second, each naming the sender.
    rejections = [text for text in warnings if text.startswith("controller at t = ") and "rejected" in text]
    assert all(f"from udp://127.0.0.1:{board.port}: " in text for text in rejections), rejections
    assert rejections[4].endswith("; later ones are logged at most once every 1 s")
    assert all("datagrams since the last such message" in text for text in rejections[5:]), rejections
    assert len(rejections) <= 5 + 1 + run["wall_time_s"] / 1.0, len(rejections)


def test_c_board_closes_the_loop_in_real_time(fmu_dir, reference, tmp_path, c_board) -> None:
    board, port = start_board([str(c_board), "0"])
    factor = 8.0
    try:
        # The board drops malformed requests and answers a valid one, echoing sequence and time.
        request = wire.encode_request(41, 0.41, [0.0] * 18 + [0.0] * 6 + [1.0, -1.0, 3.5, 0.0, 0.0, 0.2])
        replies = exchange(port, [request[:100], b"\0" * 264, request[:4] + b"\x07" + request[5:], request])
        assert len(replies) == 1
        values = wire.check_reply(replies[0], 41, 0.41)
        assert all(abs(f) <= 107.0 for f in values[:6]) and any(values[:6])
        done = subjugator_run(fmu_dir, tmp_path / "run", "SubjugatorHILProxy",
                              [f"controller.port={port}", f"controller.deadline={LENIENT_DEADLINE}",
                               "controller.host=localhost"],
                              extra=["--real-time", str(factor)])
    finally:
        stop(board)
    assert done.returncode == 0, done.stderr
    series = read_csv(tmp_path / "run" / "timeseries.csv")
    assert series["controller.missed_deadlines"][-1] == 0 == series["controller.rejected_replies"][-1]
    # A PD law of its own, not the SMC: the forces differ, the circle is reached all the same.
    assert np.max(np.abs(series["controller.f_xL"] - reference["controller.f_xL"])) > 1.0
    late = series["time"] >= STOP - 5.0
    assert np.max(position_error(series)[late]) < 0.3
    radius = np.hypot(series["plant.x"], series["plant.y"])
    assert np.max(np.abs(radius[late] - 6.0)) < 0.1 and np.max(np.abs(series["plant.z"][late] - 4.0)) < 0.05
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["real_time_factor"] == factor and metrics["wall_time_s"] >= STOP / factor
    for key in ("lateness_p50_s", "lateness_p99_s", "lateness_max_s"):
        assert 0.0 <= metrics[key] <= metrics["lateness_max_s"]
    assert isinstance(metrics["overruns"], int) and 0 <= metrics["overruns"] <= metrics["steps"]


def test_absent_board_fails_initialisation_clearly(fmu_dir, tmp_path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:   # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    done = subjugator_run(fmu_dir, tmp_path, "SubjugatorHILProxy",
                          [f"controller.port={port}", "controller.init_timeout=0.3"], stop=1.0)
    assert done.returncode != 0
    assert f"no reply from the board at udp://127.0.0.1:{port} within init_timeout = 0.3 s" in done.stderr
    assert "fmi2ExitInitializationMode" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.parametrize("setting, message", [
    ("controller.fallback=2", "parameter fallback = 2 must be 0 (hold last command) or 1 (zero thrust)"),
    ("controller.deadline=0", "parameter deadline = 0.0 must be > 0"),
    ("controller.host=no-such-board.invalid", "parameter host = 'no-such-board.invalid': cannot resolve it"),
    ("controller.max_miss_share=1.5", "parameter max_miss_share = 1.5 must be <= 1"),
    ("controller.max_miss_share=-0.1", "parameter max_miss_share = -0.1 must be >= 0"),
    ("controller.miss_window=0", "parameter miss_window = 0 must be >= 1"),
])
def test_bad_proxy_parameters_are_named(fmu_dir, tmp_path, setting: str, message: str) -> None:
    done = subjugator_run(fmu_dir, tmp_path, "SubjugatorHILProxy", [setting], stop=1.0)
    assert done.returncode != 0
    assert message in done.stderr and "Traceback" not in done.stderr, done.stderr

"""``subjugator hil-serve``: the sliding-mode controller behind the HIL wire protocol.

It stands in for the controller board: a separate process that answers
each REQUEST of the proxy FMU (fmus/controller/hil_proxy_fmu.py) with the
REPLY the board would send (docs/hil_protocol.md).  The law is the one the
SMC FMU runs, SlidingModeController with the nominal vehicle and the
default gains of fmus/controller/sliding_mode.py, so a loop closed through
hil-serve reproduces the in-process run exactly when no deadline is missed.

It answers the newest request only: before computing, it reads every request
already waiting and skips the older ones from the same sender
(docs/hil_protocol.md, "Answer the newest"), so after a stall it is back in
step at once instead of answering requests whose deadlines have passed.
"""
from __future__ import annotations

import socket
import sys

import numpy as np

from subjugator.fmus.common.hil_protocol import (REQUEST, REQUEST_SIZE, Frame, ProtocolError, decode,
                                      encode_reply)
from subjugator.fmus.common.vehicle_constraints import PARAMETER_SETS
from subjugator.fmus.controller.sliding_mode import (ETA, LAMBDA, PHI, UNCERTAINTY_BOUND,
                                          SlidingModeController, SlidingModeGains)

#: Malformed requests reported one by one on stderr; later ones are only counted.
REJECTIONS_REPORTED = 5


#: The vehicle model a stand-in board's SMC uses unless told: that of paper.ssd, the
#: system `run --replace controller=hil` runs by default.
DEFAULT_VEHICLE = "paper_printed"


def default_controller(vehicle: str = DEFAULT_VEHICLE) -> SlidingModeController:
    """The SMC FMU's law with its default gains and the vehicle model ``vehicle`` (a name of
    fmus/common/vehicle_constraints.py PARAMETER_SETS): that of the system the board stands
    in for, whose own SMC binds it (paper.ssd the paper's printed set, every other system
    the physical one)."""
    gains = SlidingModeGains(np.array(LAMBDA, dtype=float), np.array(ETA, dtype=float),
                             np.array(PHI, dtype=float), float(UNCERTAINTY_BOUND))
    return SlidingModeController(PARAMETER_SETS[vehicle].parameters, gains)


def reply_to(law: SlidingModeController, frame: Frame) -> bytes:
    """The REPLY to one decoded REQUEST."""
    return encode_reply(frame.sequence, frame.time, law.outputs(list(frame.values)))


def answer(law: SlidingModeController, datagram: bytes) -> bytes:
    """The REPLY to one REQUEST datagram; ProtocolError if it is not a valid request."""
    return reply_to(law, decode(datagram, REQUEST))


def waiting(server: socket.socket) -> list[tuple[bytes, tuple]]:
    """The datagrams already in the socket's receive queue, without waiting."""
    found = []
    server.setblocking(False)
    try:
        while True:
            try:
                found.append(server.recvfrom(REQUEST_SIZE + 1))
            except ConnectionError:  # an ICMP error about an earlier reply
                continue
    except BlockingIOError:
        pass
    finally:
        server.setblocking(True)
    return found


def serve(host: str, port: int, report_every: int = 0, vehicle: str = DEFAULT_VEHICLE) -> int:
    """Answer requests until interrupted; one line on stdout says where it listens."""
    law = default_controller(vehicle)
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_DGRAM) as server:
        server.bind((host, port))
        bound = server.getsockname()
        print(f"hil-serve: listening on udp://{bound[0]}:{bound[1]}", flush=True)
        served = rejected = skipped = 0
        while True:
            try:
                first = server.recvfrom(REQUEST_SIZE + 1)   # longer ones arrive cut
            except ConnectionError:      # an ICMP error about an earlier reply: that client is gone
                continue
            newest: dict[tuple, Frame] = {}    # per sender: one board may serve several simulations
            valid = 0
            for datagram, sender in [first, *waiting(server)]:
                try:
                    frame = decode(datagram, REQUEST)
                except ProtocolError as why:
                    rejected += 1
                    if rejected <= REJECTIONS_REPORTED:
                        print(f"hil-serve: rejected a datagram from {sender[0]}:{sender[1]}: {why}",
                              file=sys.stderr, flush=True)
                    continue
                valid += 1
                if sender not in newest or frame.sequence >= newest[sender].sequence:   # ties: the later
                    newest[sender] = frame
            skipped += valid - len(newest)
            for sender, frame in newest.items():
                try:
                    server.sendto(reply_to(law, frame), sender)
                except OSError as error:     # one unreachable client must not stop the board
                    print(f"hil-serve: reply to {sender[0]}:{sender[1]} failed: {error}",
                          file=sys.stderr, flush=True)
                    continue
                served += 1
                if report_every and served % report_every == 0:
                    print(f"hil-serve: served {served} requests ({rejected} rejected, {skipped} skipped "
                          f"for a newer one)", flush=True)

"""The hardware-in-the-loop wire protocol (version 2), docs/hil_protocol.md.

One UDP datagram carries one frame: a 24-byte little-endian header and a
fixed number of IEEE-754 binary64 values.  The simulation (the proxy FMU)
sends a REQUEST with the controller's 30 inputs each communication step; the
board answers with a REPLY carrying the 12 outputs, echoing the request's
sequence number and time.  Lengths are fixed per message type, so a
microcontroller can check a frame with a length test and four comparisons,
and every field sits at its natural alignment.

Version 2 differs from version 1 in one field: the sequence number is an
unsigned 64-bit integer at offset 8, where version 1 had a 32-bit sequence
followed by a 32-bit reserved word that was always 0.  Below 2**32 the eight
bytes are the same; the 64-bit number never wraps (2**64 steps of 10 ms are
5.8e9 years), so "newer" is a plain comparison.

This module is shipped inside the proxy FMU (imported relatively) and is
imported from the repository by ``subjugator hil-serve``; it depends on the
standard library and the contract's names only (no numpy in the frame path).
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass

from .controller_interface import SURFACE_NAMES
from .reference import REFERENCE_ACCELERATION, REFERENCE_POSE, REFERENCE_RATE
from .vehicle import MOTOR_NAMES, STATE_NAMES

#: The four bytes ``S J H L`` ("SubJugator Hardware Loop") read as a little-endian uint32.
MAGIC = 0x4C484A53
VERSION = 2
#: Message types (header byte 5).
REQUEST = 1
REPLY = 2
#: UDP port the board listens on unless told otherwise: an unassigned port
#: in the IANA registered range, chosen once here.
DEFAULT_PORT = 47800

#: Header: magic u32, version u8, type u8, value count u16, sequence u64,
#: simulation time f64; then ``count`` f64 values.
HEADER = struct.Struct("<IBBHQd")
HEADER_SIZE = HEADER.size            # 24 bytes

#: The controller's inputs in the contract's order (ControllerPorts, fmus/controller/controller_fmu.py).
REQUEST_NAMES: tuple[str, ...] = REFERENCE_POSE + REFERENCE_RATE + REFERENCE_ACCELERATION + STATE_NAMES
#: The controller's outputs: six motor forces (N), then s (m/s, rad/s).
REPLY_NAMES: tuple[str, ...] = MOTOR_NAMES + SURFACE_NAMES

COUNTS = {REQUEST: len(REQUEST_NAMES), REPLY: len(REPLY_NAMES)}
FRAMES = {kind: struct.Struct(f"<IBBHQd{count}d") for kind, count in COUNTS.items()}
REQUEST_SIZE = FRAMES[REQUEST].size  # 264 bytes
REPLY_SIZE = FRAMES[REPLY].size      # 120 bytes
#: Sequence numbers are 0 <= sequence < SEQUENCE_LIMIT; they never wrap.
SEQUENCE_LIMIT = 2 ** 64


class ProtocolError(ValueError):
    """A datagram that is not a valid frame of the expected type; the text says why."""


class LateReply(ProtocolError):
    """A valid reply to an earlier request than the current one: its deadline
    has passed (or it repeats a reply already used).  Not a fault of the
    board's framing: the proxy drops it unused and counts it apart."""


@dataclass(frozen=True)
class Frame:
    kind: int
    sequence: int
    time: float
    values: tuple[float, ...]


def encode(kind: int, sequence: int, time: float, values) -> bytes:
    """One frame of type ``kind`` (REQUEST or REPLY) with exactly its number of values."""
    if not 0 <= sequence < SEQUENCE_LIMIT:
        raise ValueError(f"sequence {sequence} is outside 0 .. 2**64 - 1")
    return FRAMES[kind].pack(MAGIC, VERSION, kind, COUNTS[kind], sequence, time, *values)


def encode_request(sequence: int, time: float, values) -> bytes:
    return encode(REQUEST, sequence, time, values)


def encode_reply(sequence: int, time: float, values) -> bytes:
    return encode(REPLY, sequence, time, values)


def decode(datagram: bytes, kind: int) -> Frame:
    """Check and unpack a frame of type ``kind``; raise ProtocolError naming the first fault.

    The checks run in the order of docs/hil_protocol.md: length, magic,
    version, type, count, then the values must be finite.
    """
    frame = FRAMES[kind]
    if len(datagram) != frame.size:
        raise ProtocolError(f"length {len(datagram)} bytes, expected {frame.size}")
    magic, version, got_kind, count, sequence, time, *values = frame.unpack(datagram)
    if magic != MAGIC:
        raise ProtocolError(f"magic 0x{magic:08X}, expected 0x{MAGIC:08X}")
    if version != VERSION:
        hint = " (a version-1 peer: docs/hil_protocol.md, 'Changes from version 1')" if version == 1 else ""
        raise ProtocolError(f"version {version}, expected {VERSION}{hint}")
    if got_kind != kind:
        raise ProtocolError(f"message type {got_kind}, expected {kind}")
    if count != COUNTS[kind]:
        raise ProtocolError(f"value count {count}, expected {COUNTS[kind]}")
    if not all(map(math.isfinite, values)) or not math.isfinite(time):
        raise ProtocolError("a value is not finite")
    return Frame(got_kind, sequence, time, tuple(values))


def check_reply(datagram: bytes, sequence: int, time: float) -> tuple[float, ...]:
    """The 12 values of the reply to the current request (sequence, time).

    Raises LateReply for a valid reply to an earlier request (a smaller
    sequence number), ProtocolError for anything else that is not the reply:
    a malformed frame, a sequence number not sent yet, or the right sequence
    number with another time.
    """
    frame = decode(datagram, REPLY)
    if frame.sequence < sequence:
        raise LateReply(f"sequence {frame.sequence} answers an earlier request than the current {sequence}")
    if frame.sequence > sequence:
        raise ProtocolError(f"sequence {frame.sequence}, newer than the current request's {sequence}: "
                            f"never sent")
    if frame.time != time:
        raise ProtocolError(f"time {frame.time!r} s, expected {time!r} s")
    return frame.values

"""The figure process: the other end of :class:`subjugator.reports.figure_worker.FigureWorker`.

It reads messages from its stdin (a header, then the rows it names), draws each
message's figures into memory and, on "write", writes them all and answers with their
paths on one JSON line (or with the one line of its failure).  At the end of its input
without "write" (the run failed or was interrupted) it writes nothing.

What it costs is what the default run waits for, so it loads no more than it draws
with: numpy, matplotlib and the figure makers (not the engine, not fmpy); and where it
can, the run's process forks it (:class:`ForkedProcess`) rather than starting a new
interpreter, so that Python, numpy and this package, already loaded, are not loaded
again (0.18 s CPU of its 0.8 s start).  Python's
cyclic garbage collector is off for its few seconds of life: matplotlib's artists make
thousands of objects, and each collection walked all of them, about a tenth of the
drawing's CPU time (cProfile); what the figures hold is freed when the process ends.
"""
from __future__ import annotations

import gc
import io
import json
import os
import pickle
import signal
import struct
import sys
import threading
from pathlib import Path
from typing import BinaryIO

import numpy as np

_LENGTH = struct.Struct("<Q")


def send(stream: BinaryIO, header: dict, data: np.ndarray | None = None) -> None:
    """One message: ``header`` (pickled, length first), then ``data``'s float64 bytes
    (its shape in the header)."""
    if data is not None:
        data = np.ascontiguousarray(data, dtype=np.float64)
        header = {**header, "shape": data.shape}
    blob = pickle.dumps(header)
    stream.write(_LENGTH.pack(len(blob)) + blob)
    if data is not None:
        stream.write(memoryview(data).cast("B"))
    stream.flush()


def receive(stream: BinaryIO) -> tuple[dict | None, np.ndarray | None]:
    """The next message, (None, None) at the end of the stream."""
    prefix = stream.read(_LENGTH.size)
    if len(prefix) < _LENGTH.size:
        return None, None
    header = pickle.loads(_read_exactly(stream, _LENGTH.unpack(prefix)[0]))
    if "shape" not in header:
        return header, None
    data = np.empty(header["shape"])
    view = memoryview(data).cast("B")
    done = 0
    while done < len(view):
        got = stream.readinto(view[done:])
        if not got:
            raise EOFError("the rows ended early")
        done += got
    return header, data


def _read_exactly(stream: BinaryIO, size: int) -> bytes:
    blob = stream.read(size)
    if len(blob) < size:
        raise EOFError("a message ended early")
    return blob


def warm_up() -> None:
    """One small figure with text and a legend: loads matplotlib's fonts and its
    renderer before the rows arrive, while the run still steps."""
    from subjugator.reports.plots import new_figure
    fig, axes = new_figure(2, 2)
    axes[0, 0].plot([1, 2], [1, 10], label="warm-up")
    axes[0, 0].legend()
    axes[0, 0].set_title("warm-up")
    fig.savefig(io.BytesIO(), format="png")


def serve(stdin: BinaryIO, stdout) -> int:
    """The process's loop (see the module's docstring)."""
    from subjugator.engine.result import RunResult
    from subjugator.reports.files import FIGURE_FILES, atomic_path
    from subjugator.reports.plots import FIGURE_MAKERS, drawable
    drawn: dict[str, bytes] = {}
    name = "reading the rows"
    try:
        while True:
            name = "reading the rows"
            header, data = receive(stdin)
            if header is None:
                return 0
            if "write" in header:
                directory = Path(header["write"])
                directory.mkdir(parents=True, exist_ok=True)
                written = []
                for name in FIGURE_FILES:
                    if name in drawn:
                        with atomic_path(directory / name) as partial:
                            partial.write_bytes(drawn[name])
                        written.append(str(directory / name))
                print(json.dumps({"written": written}), file=stdout, flush=True)
                return 0
            result = RunResult(header["columns"], data, [], 0.0, len(data) - 1)
            for name in drawable(result, header["files"]):
                buffer = io.BytesIO()
                FIGURE_MAKERS[name](result, buffer, header["command"])
                drawn[name] = buffer.getvalue()
    except Exception as error:           # one line for the run's report, never a traceback
        text = " ".join(str(error).split())
        print(json.dumps({"error": f"{name}: {type(error).__name__}: {text}"}), file=stdout, flush=True)
        return 1


def main(stdin: BinaryIO | None = None) -> int:
    gc.disable()
    warm_up()
    return serve(sys.stdin.buffer if stdin is None else stdin, sys.stdout)


def can_fork() -> bool:
    """Whether this process can fork the figure process: a POSIX fork, and no thread
    but this one (a fork copies only the calling thread, and whatever lock another
    holds stays held in the child)."""
    return hasattr(os, "fork") and threading.active_count() == 1


class ForkedProcess:
    """The figure process as a fork of this one, with what FigureWorker uses of a
    ``subprocess.Popen``: ``stdin`` (the rows), ``stdout`` (its answer, its stderr
    too), ``wait`` and ``kill``.  The child runs :func:`main` and leaves by
    ``os._exit``, never returning into the code that forked it."""

    def __init__(self) -> None:
        rows_read, rows_write = os.pipe()
        answer_read, answer_write = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        self.pid = os.fork()
        if self.pid == 0:                                        # the child
            code = 1
            try:
                os.close(rows_write)
                os.close(answer_read)
                os.dup2(answer_write, 1)
                os.dup2(answer_write, 2)
                os.close(answer_write)
                # the answer and any stray text on the new fds 1 and 2, whatever this
                # process's sys.stdout was (a test runner's capture, say)
                sys.stdout = os.fdopen(1, "w", closefd=False)
                sys.stderr = os.fdopen(2, "w", closefd=False)
                signal.signal(signal.SIGINT, signal.SIG_DFL)    # Ctrl-C ends it, as the run's process
                code = main(os.fdopen(rows_read, "rb"))
            finally:
                try:
                    sys.stdout.flush()
                    sys.stderr.flush()
                finally:
                    os._exit(code)
        os.close(rows_read)
        os.close(answer_write)
        self.stdin = os.fdopen(rows_write, "wb")
        self.stdout = os.fdopen(answer_read, "rb")
        self.returncode: int | None = None

    def wait(self) -> int:
        if self.returncode is None:
            _, status = os.waitpid(self.pid, 0)
            self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


if __name__ == "__main__":
    sys.exit(main())

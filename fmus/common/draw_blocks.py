"""Random draws of one fixed size at every step, served from blocks drawn in one call.

A numpy Generator fills an array number by number from its bit generator, so one
``standard_normal((rows, size))`` is ``rows`` successive ``standard_normal(size)``,
number for number, and leaves the bit generator where they would
(tests/unit/test_draw_blocks.py checks both, for the normal and the uniform draws).
A row of a ready list costs a few ns; a Generator call about 1.5 us, which a plant
with five noise streams paid five times a step.

For the FMU state a stream is where its current block began (the bit generator's
state before it was drawn) and how many rows have been taken: a restore sets that
state and draws the block again, which gives the same rows.  A stream with no row of a
block pending (none drawn, none taken yet, or all taken) is the state its next block
would be drawn from, so that the same stream has one state whichever way it got there.
"""
from __future__ import annotations

import numpy as np

#: Rows per block: the block's draw and its tolist(), spread over that many steps,
#: cost about 0.1 us a step; a block of 8 numbers a row is 16 KiB.
BLOCK_ROWS = 256


class DrawBlock:
    """The next ``size`` standard normal (``kind`` "normal") or uniform [0, 1)
    (``kind`` "uniform") numbers of ``generator`` at each :meth:`next`, as a list
    (:meth:`next_array`: as an array).  Nothing else may draw from ``generator``
    once the first block is drawn."""

    __slots__ = ("_generator", "size", "_draw", "_rows", "_array", "_list", "_taken", "_block_start")

    def __init__(self, generator: np.random.Generator, size: int, kind: str = "normal",
                 rows: int = BLOCK_ROWS) -> None:
        draws = {"normal": generator.standard_normal, "uniform": generator.random}
        if kind not in draws:
            raise KeyError(f"draw kind {kind!r} is not one of {', '.join(draws)}")
        self._generator, self.size, self._draw, self._rows = generator, size, draws[kind], rows
        self._array = np.empty((0, size))
        self._list: list[list[float]] = []
        self._taken = 0
        self._block_start: dict | None = None     # bit generator state before the current block

    def next(self) -> list[float]:
        if self._taken == len(self._list):
            self._draw_block()
        row = self._list[self._taken]
        self._taken += 1
        return row

    def next_array(self) -> np.ndarray:
        """:meth:`next` as a read-only row of the block (no list, for numpy arithmetic)."""
        if self._taken == len(self._list):
            self._draw_block()
        row = self._array[self._taken]
        self._taken += 1
        return row

    def give_back(self) -> None:
        """Un-take the row :meth:`next` or :meth:`next_array` gave last: the step that took
        it was refused, and the next call gives that row again."""
        self._taken -= 1

    def _draw_block(self) -> None:
        self._block_start = self._generator.bit_generator.state
        self._array = self._draw((self._rows, self.size))
        self._array.flags.writeable = False
        self._list = self._array.tolist()
        self._taken = 0

    def state(self) -> dict:
        """Where the stream is, JSON-ready (see the module's docstring)."""
        if self._block_start is None or self._taken == len(self._list):   # no row pending
            return {"generator": self._generator.bit_generator.state, "taken": None}
        if self._taken == 0:
            return {"generator": self._block_start, "taken": None}
        return {"generator": self._block_start, "taken": self._taken}

    def restore(self, state: dict) -> None:
        """Inverse of :meth:`state`."""
        self._generator.bit_generator.state = state["generator"]
        if state["taken"] is None:
            self._array, self._list, self._taken, self._block_start = np.empty((0, self.size)), [], 0, None
        else:
            self._draw_block()
            self._taken = int(state["taken"])

    def take_rest(self) -> np.ndarray:
        """Every row of the current block not yet taken (a new block first if none is
        left), all marked taken: what as many :meth:`next_array` calls would give, at
        once (an ensemble takes the rows of all its runs' streams in one array)."""
        if self._taken == len(self._list):
            self._draw_block()
        rows = self._array[self._taken:]
        self._taken = len(self._list)
        return rows

"""Progress bars (tqdm) for the commands that take more than a couple of seconds:
shown on a terminal, quiet otherwise unless asked for (``--progress``)."""
from __future__ import annotations

import sys

from orchestration.engine.observers import Progress

#: Communication steps between two updates of a run's bar (300 s at 10 ms: 60 updates).
STEPS_PER_UPDATE = 500


def wanted(forced: bool) -> bool:
    return forced or sys.stderr.isatty()


class RunBar(Progress):
    """A run's simulated time as a tqdm bar on stderr."""

    def __init__(self, label: str, step_size: float) -> None:
        self._label, self._step_size, self._bar = label, step_size, None
        super().__init__(self._update, every=STEPS_PER_UPDATE)

    def _update(self, done: int, total: int) -> None:
        if self._bar is None:
            from tqdm import tqdm
            self._bar = tqdm(total=total * self._step_size, desc=self._label, file=sys.stderr, leave=False,
                             dynamic_ncols=True, bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} "
                                                            "s simulated [{elapsed}<{remaining}]")
        self._bar.n = done * self._step_size
        self._bar.refresh()

    def finished(self, execution, error) -> None:
        super().finished(execution, error)
        if self._bar is not None:
            self._bar.close()

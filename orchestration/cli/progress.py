"""Progress bars (tqdm) for the commands that take more than a couple of seconds:
shown on a terminal, quiet otherwise unless asked for (``--progress``)."""
from __future__ import annotations

import sys

from subjugator.engine.observers import Progress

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


class StepBar:
    """Steps taken out of a total, for loops the engine does not run (libcosim's)."""

    def __init__(self, label: str, forced: bool) -> None:
        self._label, self._shown, self._bar = label, wanted(forced), None

    def __enter__(self) -> "StepBar":
        return self

    def update(self, done: int, total: int) -> None:
        if not self._shown:
            return
        if self._bar is None:
            from tqdm import tqdm
            self._bar = tqdm(total=total, desc=self._label, unit="step", file=sys.stderr, leave=False,
                             dynamic_ncols=True)
        self._bar.n = done
        self._bar.refresh()

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()


class WaitBar:
    """Processes finished out of those started, with the time elapsed, for work
    done in other processes that report nothing while they run."""

    def __init__(self, label: str, names: tuple[str, ...], forced: bool) -> None:
        self._bar = None
        if wanted(forced):
            from tqdm import tqdm
            self._bar = tqdm(total=len(names), desc=label, unit="run", file=sys.stderr, leave=False,
                             dynamic_ncols=True, bar_format="{desc}: {n}/{total} finished{postfix} [{elapsed}]")

    def __enter__(self) -> "WaitBar":
        return self

    def update(self, finished: list[str]) -> None:
        if self._bar is not None:
            self._bar.n = len(finished)
            self._bar.set_postfix_str(", ".join(finished), refresh=True)

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()


class StageBar:
    """Which of a few long stages runs now (each a tool in its own process)."""

    def __init__(self, label: str, stages: tuple[str, ...], forced: bool) -> None:
        self._stages, self._bar = stages, None
        if wanted(forced):
            from tqdm import tqdm
            self._bar = tqdm(total=len(stages), desc=label, unit="stage", file=sys.stderr, leave=False,
                             dynamic_ncols=True, bar_format="{desc}: {n}/{total} done{postfix} [{elapsed}]")

    def __enter__(self) -> "StageBar":
        return self

    def start(self, name: str) -> None:
        if self._bar is not None:
            self._bar.n = self._stages.index(name) if name in self._stages else self._bar.n
            self._bar.set_postfix_str(f"running {name}", refresh=True)

    def __exit__(self, *exc) -> None:
        if self._bar is not None:
            self._bar.close()

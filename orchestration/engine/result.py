"""What a run leaves behind: the recorded rows and how the run ended."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class RunResult:
    columns: list[str]
    data: np.ndarray                 # rows recorded so far, first column time
    order: list[str]
    wall_time_s: float
    steps: int
    error: Exception | None = None
    messages: dict[str, list] = field(default_factory=dict)
    released: list[str] = field(default_factory=list)   # components terminated and freed
    notices: list[str] = field(default_factory=list)    # what the user should know (dropped bindings, ...)
    stop_time: float | None = None   # the requested end of the run, s (the last row's time may be earlier)

    @property
    def reached_time(self) -> float:
        """The time of the last row recorded, s (0 if none)."""
        return float(self.data[-1, 0]) if len(self.data) else 0.0

    @property
    def ok(self) -> bool:
        return self.error is None

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]

    def has(self, *names: str) -> bool:
        return all(name in self.columns for name in names)

"""What the small seed studies share (integral_comparison.py, thruster_faults.py,
path_following.py): their runs on a pool of processes, and their summary.json (every run's
record and the summary) and summary.md (the report) written side by side."""
from __future__ import annotations

import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Callable, Iterable

from subjugator.paths import REPO


def run_jobs(run: Callable[[tuple], dict], jobs: Iterable[tuple], workers: int) -> list[dict]:
    """``run(job)`` for every job, ``workers`` processes at a time, in the jobs' order."""
    with ProcessPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(run, jobs))


def shown(path: Path) -> Path:
    """``path`` as a report names it: relative to the checkout when inside it."""
    return path.relative_to(REPO) if path.is_relative_to(REPO) else path


def write_summary(out: Path, rows: list[dict], summary: dict, report: str) -> None:
    """summary.json and summary.md into ``out``; the report is printed too."""
    out.mkdir(parents=True, exist_ok=True)
    (out / "summary.json").write_text(json.dumps({"rows": rows, "summary": summary}, indent=1) + "\n",
                                      encoding="utf-8")
    (out / "summary.md").write_text(report, encoding="utf-8")
    print(report)

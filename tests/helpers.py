"""Running the command line in a fresh process, as a user would.

pythonfmu FMUs do not unload cleanly, so every simulation in the tests runs
in its own process.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FMU_DIRECTORY = REPO / "build" / "fmus"


def subjugator(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Run ``subjugator ARGS`` from the repository root and capture its output."""
    return subprocess.run([sys.executable, "-m", "orchestration.cli", *args], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout)


def run_metrics(out: Path, *args: str) -> dict:
    """``subjugator run --no-plots --out OUT ARGS``; fails the test on a non-zero exit."""
    done = subjugator("run", "--no-plots", "--out", str(out), *args)
    assert done.returncode == 0, done.stderr
    return json.loads((out / "metrics.json").read_text())

"""A run is "ok" only if its vehicle settled on the path and stayed within the tracking
bound to the end, whatever its stop time: one that never settles, or that ends beyond
the bound, is "tracking_lost" (exit 4, one line saying why)."""
from __future__ import annotations

import json
from pathlib import Path

from helpers import subjugator


def _lost(done, out: Path) -> dict:
    metrics = json.loads((out / "metrics.json").read_text())
    assert done.returncode == 4, done.stderr
    assert metrics["status"] == "tracking_lost"
    lines = [line for line in done.stderr.splitlines() if "tracking lost" in line]
    assert len(lines) == 1 and lines[0] == f"subjugator run: {metrics['tracking_lost']}", done.stderr
    return metrics


def test_a_short_run_that_ends_off_the_path_is_not_ok(tmp_path: Path) -> None:
    """hydro_scale = 2 for 60 s ends 1.7 m off the path: not ok (the same run to 100 s exits 4 too)."""
    done = subjugator("run", "--set", "plant.hydro_scale=2", "--stop-time", "60", "--no-plots",
                      "--out", str(tmp_path))
    metrics = _lost(done, tmp_path)
    assert metrics["final_position_error_m"] > 1.0 and metrics["settling_time_s"] is None
    assert "never stayed below 0.5 m" in metrics["tracking_lost"] and "t = 60 s" in metrics["tracking_lost"]


def test_a_run_too_short_to_settle_is_not_ok_and_says_how_to_skip_the_check(tmp_path: Path) -> None:
    done = subjugator("run", "--stop-time", "2", "--no-plots", "--out", str(tmp_path / "short"))
    metrics = _lost(done, tmp_path / "short")
    assert "--tracking-bound inf" in metrics["tracking_lost"]
    unchecked = subjugator("run", "--stop-time", "2", "--no-plots", "--tracking-bound", "inf",
                           "--out", str(tmp_path / "unchecked"))
    assert unchecked.returncode == 0, unchecked.stderr
    assert json.loads((tmp_path / "unchecked" / "metrics.json").read_text())["status"] == "ok"


def test_a_settled_run_within_the_bound_is_ok(tmp_path: Path) -> None:
    done = subjugator("run", "--stop-time", "20", "--no-plots", "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["status"] == "ok" and "tracking_lost" not in metrics

"""A run whose vehicle leaves the path is not "ok": status tracking_lost, exit 4, one line."""
from __future__ import annotations

import json
from pathlib import Path

from helpers import subjugator


def test_a_strong_current_with_the_papers_ekf_loses_the_path(tmp_path: Path) -> None:
    """0.2 m/s of current takes the paper's loop about 57 m off the path: never status "ok"."""
    done = subjugator("run", "--no-plots", "--stop-time", "120", "--set", "plant.current_north=0.2",
                      "--out", str(tmp_path))
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert done.returncode == 4, done.stderr
    assert metrics["status"] == "tracking_lost" and metrics["final_position_error_m"] > 10.0
    lines = [line for line in done.stderr.splitlines() if "tracking lost" in line]
    assert len(lines) == 1 and lines[0].startswith("subjugator run: tracking lost: ")
    assert any((tmp_path / f"timeseries.{kind}").exists() for kind in ("csv", "parquet"))   # the run is kept


def test_the_bound_is_a_parameter_and_a_bad_one_is_refused(tmp_path: Path) -> None:
    done = subjugator("run", "--no-plots", "--stop-time", "120", "--set", "plant.current_north=0.2",
                      "--tracking-bound", "inf", "--out", str(tmp_path / "unchecked"))
    assert done.returncode == 0, done.stderr
    bad = subjugator("run", "--no-plots", "--stop-time", "1", "--tracking-bound", "0",
                     "--out", str(tmp_path / "bad"))
    assert bad.returncode == 2
    assert "--tracking-bound 0.0: the bound must be a positive number of metres" in bad.stderr

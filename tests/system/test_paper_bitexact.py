"""systems/paper.ssd with the plant's effects at their defaults reproduces the committed
results/paper/metrics.json to the bit: the plant's effects (current, biases, DVL, ...) change nothing when off."""
from __future__ import annotations

import json
from pathlib import Path

from helpers import run_metrics

from subjugator.paths import REPO

#: Figures that depend on the machine or the command, not on the simulation.
NOT_SIMULATED = {"wall_time_s", "command", "provenance"}
#: What the provenance says of the checkout, not of the run: where it is and its commit.
CHECKOUT = {"system_file", "git_commit", "git_dirty"}


def test_the_paper_run_equals_its_committed_metrics_to_the_bit(tmp_path: Path) -> None:
    committed = json.loads((REPO / "results" / "paper" / "metrics.json").read_text())
    metrics = run_metrics(tmp_path)
    for name, value in committed.items():
        if name not in NOT_SIMULATED:
            assert metrics[name] == value, f"{name}: {metrics[name]!r}, committed {value!r}"
    if "provenance" in committed:
        made, kept = ({k: v for k, v in p.items() if k not in CHECKOUT}
                      for p in (metrics["provenance"], committed["provenance"]))
        assert made == kept
    assert metrics["steps"] == 30000 and metrics["status"] == "ok"

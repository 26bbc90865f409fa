"""subjugator study evaluate, short (--quick: two held-out scenarios, two seeds; 5 s runs):
every candidate runs the same scenarios and seeds (paired), the report gives every metric
of every candidate with its interval and worst case and every paired comparison with its
verdict, and a resumed study reruns nothing."""
from __future__ import annotations

import json

import pytest

from subjugator.cli.main import main
from subjugator.studies.evaluation import CANDIDATES, METRICS, comparison_pairs

pytestmark = pytest.mark.system


def test_evaluate_is_paired_reports_every_metric_and_resumes(tmp_path, capsys) -> None:
    out = tmp_path / "evaluation"
    options = ["study", "evaluate", "--quick", "--stop-time", "5", "--workers", "2", "--out", str(out)]
    assert main(options) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["meta"]["scenario_set"] == "held_out" and summary["meta"]["seeds"] == 2
    runs = sorted(p.name for p in (out / "runs").iterdir())
    assert len(runs) == 2 * 2 * len(CANDIDATES)
    keys = {c: sorted(r.replace(f".{c}.", ".") for r in runs if f".{c}." in r) for c in CANDIDATES}
    assert all(k == keys[CANDIDATES[0]] for k in keys.values())          # paired: the same scenario.seed each
    rows = summary["metrics"]
    assert {(r["metric"], r["candidate"]) for r in rows} == {(m.key, c) for m in METRICS for c in CANDIDATES}
    itae = [r for r in rows if r["metric"] == "itae_m_s2"]
    assert all(r["ci_low"] <= r["mean"] <= r["ci_high"] and r["worst"] >= r["mean"] for r in itae)
    assert len(summary["comparisons"]) == len(METRICS) * len(comparison_pairs())
    assert all(c["verdict"] == "not significant" or c["verdict"].endswith(" better") for c in summary["comparisons"])
    report = (out / "report.md").read_text()
    assert "95 % CI (bootstrap)" in report and "Wilcoxon" in report and "not significant" in report
    assert {"metrics.png", "itae_by_scenario.png", "nees_ensemble.png"} <= {p.name for p in out.iterdir()}
    consistency = summary["consistency"]["realistic"]["smc+adaptive"]
    assert consistency["runs"] == 2 and 0.0 <= consistency["nees"]["inside"] <= 1.0
    stamps = {r: (out / "runs" / r / "outcome.json").stat().st_mtime_ns for r in runs}
    capsys.readouterr()
    assert main(options + ["--resume"]) == 0
    assert {r: (out / "runs" / r / "outcome.json").stat().st_mtime_ns for r in runs} == stamps


def test_evaluate_refuses_a_single_seed(capsys) -> None:
    assert main(["study", "evaluate", "--seeds", "1", "--out", "unused"]) == 2
    assert "at least 2" in capsys.readouterr().err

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


def test_both_estimators_read_the_same_sensor_fmus_on_a_sensor_fmu_plant(tmp_path) -> None:
    """On the realistic plant the paper EKF's candidate is realistic.ssd with its estimator
    replaced: it reads the same gyro, compass, tilt and depth FMUs (and their counters) as
    the adaptive EKF, and the plant's heave measurement, which the paper EKF needs."""
    from subjugator.paths import SYSTEMS_DIRECTORY
    from subjugator.ssp import read_ssd
    from subjugator.studies.candidate_systems import candidate_system
    from subjugator.studies.scenarios import load
    scenario = next(s for s in load() if s.name == "realistic")
    inputs = {}
    for estimator in ("ekf", "adaptive"):
        path, extra = candidate_system(scenario, estimator, SYSTEMS_DIRECTORY, tmp_path)
        system = read_ssd(path)
        assert extra == {}
        assert system.component("estimator").source.endswith(
            "SubjugatorEKF.fmu" if estimator == "ekf" else "SubjugatorAdaptiveEKF.fmu")
        inputs[estimator] = {(c.start_element, c.start_connector, c.end_connector)
                             for c in system.connections if c.end_element == "estimator"}
    sensors = {i for i in inputs["adaptive"] if i[0] in ("gyro", "compass", "tilt", "depth")}
    assert sensors and sensors <= inputs["ekf"]
    assert ("plant", "w_meas", "w_meas") in inputs["ekf"]
    assert not any(i[0] == "dvl" for i in inputs["ekf"])


def test_on_the_papers_plant_both_estimators_face_the_same_unmodelled_forces(tmp_path) -> None:
    """The paper EKF's candidate binds the plant parameters of adaptive.ssd, the system the
    adaptive EKF runs there: the same disturbance, not an undisturbed twin."""
    from subjugator.paths import SYSTEMS_DIRECTORY
    from subjugator.ssp import read_ssd
    from subjugator.studies.candidate_systems import candidate_system
    from subjugator.studies.scenarios import load
    scenario = next(s for s in load() if s.name == "steps")
    _, extra = candidate_system(scenario, "ekf", SYSTEMS_DIRECTORY, tmp_path)
    path, _ = candidate_system(scenario, "adaptive", SYSTEMS_DIRECTORY, tmp_path)
    adaptive_plant = {f"plant.{k}": v for k, (_, v) in read_ssd(path).component("plant").parameters.items()}
    disturbance = {k: v for k, v in adaptive_plant.items() if k.startswith("plant.disturbance_")}
    assert disturbance and all(extra[k] == v for k, v in disturbance.items())

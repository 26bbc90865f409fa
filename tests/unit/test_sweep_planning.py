"""A sweep's planning, statistics, tables, resume records and figure layout, without
running anything."""
from __future__ import annotations

import csv
import math
import statistics
from pathlib import Path

import numpy as np
import pytest

from subjugator.studies import figures
from subjugator.studies.grid import Experiment, parse_grid, plan
from subjugator.studies.records import completed, write_run
from subjugator.studies.runner import RunReport
from subjugator.studies.stats import spread, t_cdf, t_quantile
from subjugator.studies.tables import NOT_RUN, rounded, summary_rows, table_rows, write_results

EXPERIMENT = Experiment("systems/paper.ssd", stop_time=2.0)


def specs(seeds: int | None = 2, grid=("plant.hydro_scale=1,2", "controller=smc,pd")):
    return plan(parse_grid(list(grid)), seeds, fmu_dir=Path("/fmus"), fixed=[("plant.seed_x", "7")], keep=[])


def test_the_plan_follows_the_grid_seeds_fastest_and_sets_in_order() -> None:
    planned = specs()
    assert [dict(s.settings) for s in planned[:3]] == [
        {"plant.hydro_scale": "1", "controller": "smc", "*.seed": "0"},
        {"plant.hydro_scale": "1", "controller": "smc", "*.seed": "1"},
        {"plant.hydro_scale": "1", "controller": "pd", "*.seed": "0"}]
    assert [s.run_id for s in planned] == [f"r{i:04d}" for i in range(8)]
    first = planned[0]
    assert first.parameters == (("plant.seed_x", "7"), ("plant.hydro_scale", "1"), ("*.seed", "0"))
    assert first.replacements == (("controller", "/fmus/SubjugatorSMC.fmu"),)
    assert "--set plant.hydro_scale=1" in first.command(EXPERIMENT, Path("/out/runs/r0000"))
    assert "--stop-time 2.0" in first.command(EXPERIMENT, Path("/out"))


def test_a_fingerprint_changes_with_anything_that_changes_the_run() -> None:
    one, two = specs()[0], specs()[0]
    assert one.fingerprint(EXPERIMENT) == two.fingerprint(EXPERIMENT)
    assert one.fingerprint(EXPERIMENT) != one.fingerprint(Experiment("systems/paper.ssd", stop_time=3.0))
    assert one.fingerprint(EXPERIMENT) != specs()[1].fingerprint(EXPERIMENT)
    assert one.fingerprint(EXPERIMENT, ("a",)) != one.fingerprint(EXPERIMENT, ("b",))


@pytest.mark.parametrize("dof, quantile", [(1, 12.7062047362), (2, 4.30265272975), (4, 2.7764451052),
                                           (9, 2.26215716280), (29, 2.04522964213), (1000, 1.96233908)])
def test_student_t_quantiles_match_the_tables(dof: int, quantile: float) -> None:
    assert t_quantile(0.975, dof) == pytest.approx(quantile, rel=1e-8)
    assert t_cdf(t_quantile(0.975, dof), dof) == pytest.approx(0.975, abs=1e-12)


def test_spread_gives_mean_std_and_the_t_interval() -> None:
    values = [1.0, 2.0, 4.0, 8.0]
    found = spread(values)
    half = t_quantile(0.975, 3) * statistics.stdev(values) / 2.0
    assert (found.count, found.mean, found.std) == (4, 3.75, statistics.stdev(values))
    assert (found.ci_low, found.ci_high) == pytest.approx((3.75 - half, 3.75 + half))
    assert spread([5.0]).mean == 5.0 and spread([5.0]).std is None and spread([]).mean is None


def test_markdown_rounds_to_four_digits_and_csv_keeps_every_digit(tmp_path: Path) -> None:
    assert [rounded(t) for t in ("24.1234", "1075.27", "0.00377", "1.4e-14", "0.0", "30000", "smc", "")] == [
        "24.12", "1075", "0.00377", "1.400e-14", "0", "30000", "smc", ""]
    planned = specs(seeds=None, grid=("plant.hydro_scale=1",))
    reports = {0: RunReport(0, "r0000", "ok", metrics={"iae_m_s": 24.123456789012344, "steps": 200})}
    write_results(tmp_path, planned, reports, False, {})
    assert "24.123456789012344" in (tmp_path / "table.csv").read_text()
    assert "| 24.12 |" in (tmp_path / "table.md").read_text()


def test_summary_has_the_interval_over_successful_seeds_and_unfinished_runs_are_rows() -> None:
    planned = specs(seeds=3, grid=("plant.hydro_scale=1",))
    reports = {0: RunReport(0, "r0000", "ok", metrics={"iae_m_s": 1.0}),
               1: RunReport(1, "r0001", "ok", metrics={"iae_m_s": 3.0}),
               2: RunReport(2, "r0002", "failed", "boom", metrics={"iae_m_s": 100.0})}
    header, rows = summary_rows(planned, reports)
    row = dict(zip(header, rows[0]))
    half = t_quantile(0.975, 1) * math.sqrt(2.0) / math.sqrt(2.0)
    assert (row["runs"], row["failed"], row["iae_m_s_mean"]) == ("3", "1", "2.0")
    assert float(row["iae_m_s_ci95_low"]) == pytest.approx(2.0 - half)
    header, rows = table_rows(planned, {0: reports[0]})
    assert [r[header.index("status")] for r in rows] == ["ok", "interrupted", "interrupted"]
    assert rows[1][header.index("reason")] == NOT_RUN


def test_resume_keeps_only_complete_results_of_the_same_run(tmp_path: Path) -> None:
    planned = specs(seeds=None, grid=("plant.hydro_scale=1,2,3",))
    stamps = {s.index: s.fingerprint(EXPERIMENT, ("system-key", "fmu-key")) for s in planned}
    path = np.array([[0.0, 1.0], [0.2, 2.0]])
    write_run(tmp_path, planned[0], RunReport(0, "r0000", "ok", metrics={"iae_m_s": 0.1 + 0.2},
                                             path_columns=["time", "plant.x"], path=path, wall_time_s=1.5),
              stamps[0])
    write_run(tmp_path, planned[1], RunReport(1, "r0001", "failed", "boom"), stamps[1])
    found = completed(tmp_path, planned, stamps)
    assert list(found) == [0] and found[0].metrics["iae_m_s"] == 0.1 + 0.2 and found[0].wall_time_s == 1.5
    rebuilt = {s.index: s.fingerprint(EXPERIMENT, ("system-key", "another-fmu-key")) for s in planned}
    assert completed(tmp_path, planned, rebuilt) == {}
    with open(tmp_path / "runs" / "r0000" / "path.csv", newline="") as handle:
        assert list(csv.reader(handle)) == [["time", "plant.x"], ["0", "1"], ["0.2", "2"]]


def test_figures_take_the_first_numeric_axis_and_curves_from_the_rest() -> None:
    rows = [{"run": "r0", "controller": "smc", "plant.hydro_scale": "2", "*.seed": "0", "status": "ok"},
            {"run": "r1", "controller": "pd", "plant.hydro_scale": "2", "*.seed": "0", "status": "ok"}]
    assert figures.layout(rows) == ("plant.hydro_scale", ["controller"])
    only_fmus = [{"run": "r0", "controller": "smc", "status": "ok"}]
    assert figures.layout(only_fmus) == ("controller", [])
    assert list(figures.groups(rows, "plant.hydro_scale", ["controller"])) == ["sliding mode (SMC)", "PD baseline"]


def test_tick_labels_that_would_overlap_are_hidden() -> None:
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2.5, 2))
    ax.plot([0.5, 0.55, 0.6, 4.0], [1, 2, 3, 4])
    ax.set_xscale("log")
    figures._ticks(ax, [0.5, 0.55, 0.6, 4.0], ["0.5", "0.55", "0.6", "4"])
    figures._thin_labels(fig, [ax])
    renderer = fig.canvas.get_renderer()
    shown = sorted((t.get_window_extent(renderer) for t in ax.get_xticklabels() if t.get_visible()),
                   key=lambda box: box.x0)
    plt.close(fig)
    assert 2 <= len(shown) < 4
    assert all(a.x1 <= b.x0 for a, b in zip(shown, shown[1:]))

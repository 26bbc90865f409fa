"""``subjugator sweep``: rows in grid order, failed runs as rows, identical tables
from every executor, and the Monte-Carlo summary.  Runs are a few seconds long;
each is its own process (the sweep starts them), so this process loads no FMU."""
from __future__ import annotations

import csv
import json
import statistics
from pathlib import Path

import pytest

from orchestration.build.fmus import FMU_SOURCES, build_fmu
from orchestration.cli.main import main
from orchestration.studies.tables import METRICS

STOP = "2"


@pytest.fixture(scope="module")
def controllers(tmp_path_factory) -> Path:
    """The two controller FMUs, built for this module (the rest come from build/fmus)."""
    directory = tmp_path_factory.mktemp("fmus")
    for spec in FMU_SOURCES:
        if spec.model_identifier in ("SubjugatorSMC", "SubjugatorPD"):
            build_fmu(spec, directory)
    return directory


def sweep(out: Path, controllers: Path, *options: str, code: int = 0) -> list[dict[str, str]]:
    """The sweep through the command line; ``code``: its exit status (1: a run failed)."""
    assert main(["sweep", "--stop-time", STOP, "--fmu-dir", str(controllers), "--no-plots",
                 "--out", str(out), *options]) == code
    with open(out / "table.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def grid_runs(tmp_path_factory, controllers) -> dict[str, Path]:
    """One grid with a run that works, a plant that refuses its parameter, and a
    controller FMU that does not exist, under three executors."""
    from distributed import LocalCluster

    grid = ["--grid", "plant.hydro_scale=-1,1", "--grid", "controller=smc,/nonexistent/ctrl.fmu"]
    outs = {}
    for name, extra in (("one", ["--workers", "1"]), ("two", ["--workers", "2"])):
        outs[name] = tmp_path_factory.mktemp(name)
        sweep(outs[name], controllers, *grid, *extra, code=1)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                      dashboard_address=None) as cluster:
        outs["dask"] = tmp_path_factory.mktemp("dask")
        sweep(outs["dask"], controllers, *grid, "--scheduler", cluster.scheduler_address, code=1)
    return outs


def read(out: Path) -> list[dict[str, str]]:
    with open(out / "table.csv", newline="", encoding="utf-8") as handle:
        return list(csv.DictReader(handle))


def test_rows_follow_the_grid_and_failures_are_rows(grid_runs) -> None:
    rows = read(grid_runs["one"])
    assert [(r["plant.hydro_scale"], r["controller"]) for r in rows] == [
        ("-1", "smc"), ("-1", "/nonexistent/ctrl.fmu"), ("1", "smc"), ("1", "/nonexistent/ctrl.fmu")]
    assert [r["status"] for r in rows] == ["failed", "failed", "ok", "failed"]
    assert "hydro_scale = -1.0 must be > 0" in rows[0]["reason"]
    assert "does not exist" in rows[1]["reason"] and "/nonexistent/ctrl.fmu" in rows[1]["reason"]
    ok = rows[2]
    assert ok["reason"] == "" and int(ok["steps"]) == 200
    assert set(METRICS) <= set(ok)
    assert float(ok["iae_m_s"]) > 0 and float(ok["itae_m_s2"]) > 0
    assert float(ok["overshoot_m"]) >= 0.0
    assert (grid_runs["one"] / "runs" / ok["run"] / "path.csv").is_file()
    assert not (grid_runs["one"] / "runs" / ok["run"] / "timeseries.csv").exists()


def test_same_table_bit_for_bit_from_every_executor(grid_runs) -> None:
    for name in ("table.csv", "table.md"):
        reference = (grid_runs["one"] / name).read_bytes()
        assert (grid_runs["two"] / name).read_bytes() == reference
        assert (grid_runs["dask"] / name).read_bytes() == reference
    timing = (grid_runs["one"] / "timing.csv").read_text().splitlines()
    assert timing[0] == "run,wall_time_s" and len(timing) == 5


def test_seeds_give_mean_and_std(tmp_path, controllers) -> None:
    rows = sweep(tmp_path, controllers, "--grid", "controller=pd", "--seeds", "2", "--workers", "2")
    assert [(r["controller"], r["plant.seed"], r["status"]) for r in rows] == [
        ("pd", "0", "ok"), ("pd", "1", "ok")]
    with open(tmp_path / "summary.csv", newline="", encoding="utf-8") as handle:
        summary = list(csv.DictReader(handle))
    assert len(summary) == 1 and summary[0]["runs"] == "2" and summary[0]["failed"] == "0"
    values = [float(r["ekf_xy_error_rms_m"]) for r in rows]
    assert values[0] != values[1]               # the seeds draw different sensor noise
    assert float(summary[0]["ekf_xy_error_rms_m_mean"]) == pytest.approx(statistics.fmean(values))
    assert float(summary[0]["ekf_xy_error_rms_m_std"]) == pytest.approx(statistics.stdev(values))


def test_a_malformed_grid_is_a_clear_error(tmp_path, controllers, capsys) -> None:
    code = main(["sweep", "--grid", "plant.hydro_scale", "--out", str(tmp_path)])
    assert code == 2
    assert "expected NAME=V1,V2" in capsys.readouterr().err


def test_algorithm_reaches_every_run(tmp_path, controllers) -> None:
    rows = sweep(tmp_path, controllers, "--grid", "controller=smc", "--algorithm", "jacobi", "--workers", "1")
    assert [r["status"] for r in rows] == ["ok"]
    assert json.loads((tmp_path / "runs" / "r0000" / "metrics.json").read_text())["algorithm"] == "jacobi"

"""``subjugator study``: the catalogue names every study and finds a new one by its module
alone; an unknown name is one line with the closest; realism's runs go through the run
processes and a second run with --resume reruns nothing; a named study gives the tables
of the same ``subjugator sweep``; the missions write what ``subjugator run`` writes, on
the local run processes and on Dask alike."""
from __future__ import annotations

import json
import pkgutil
import sys
import threading
from pathlib import Path

import pytest

from subjugator.cli.main import main
from subjugator.studies import catalogue, pool, runner

pytestmark = pytest.mark.system

STUDIES = {"robustness", "uncertainty-bound", "smc-tuning", "smc-tuning-pairs", "montecarlo", "missions",
           "realism", "bench-throughput", "bench-scaling", "evaluate"}


def test_the_list_names_every_study_with_what_it_is(capsys) -> None:
    assert main(["study", "--list"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    names = [line.split()[0] for line in lines]
    modules = [m.name for m in pkgutil.iter_modules(catalogue.__path__) if not m.name.startswith("_")]
    assert set(names) == STUDIES and len(lines) == len(modules)
    assert all(len(line.split()) > 5 and line.rstrip().endswith(")") for line in lines)


def test_a_study_is_found_by_its_module_alone(tmp_path, monkeypatch, capsys) -> None:
    (tmp_path / "extra_grid.py").write_text(
        "from subjugator.studies.grid_study import GridPart, GridStudy\n"
        "STUDY = GridStudy('extra-grid', 'a study added as one file', 'out/extra',\n"
        "                  (GridPart('.', 'paper.ssd', ('plant.hydro_scale=1,2',), stop_time=1.0),))\n")
    monkeypatch.setattr(catalogue, "__path__", [*catalogue.__path__, str(tmp_path)])
    monkeypatch.delitem(sys.modules, "subjugator.studies.catalogue.extra_grid", raising=False)
    assert main(["study", "--list"]) == 0
    listed = {line.split()[0]: line for line in capsys.readouterr().out.splitlines()}
    assert listed["extra-grid"].endswith("  a study added as one file (out/extra)")
    assert main(["study", "extra-grid", "--workers", "2", "--no-plots", "--out", str(tmp_path / "out")]) == 0
    assert "2 runs, 0 failed" in capsys.readouterr().out


@pytest.mark.parametrize("name, hint", [("montecarl", "did you mean 'montecarlo'?"),
                                        ("robustnes", "did you mean 'robustness'?"), ("zzz", "")])
def test_an_unknown_study_is_one_line_with_the_closest_name(name, hint, capsys) -> None:
    assert main(["study", name]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"subjugator study: no study {name!r}")
    assert hint in err[0] and "--list" in err[0]
    assert hint or "did you mean" not in err[0]


def test_an_option_a_study_has_no_use_for_is_refused(tmp_path, capsys) -> None:
    assert main(["study", "missions", "--seeds", "3", "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.strip() == "subjugator study: study missions: it has no use for --seeds"
    assert main(["study", "realism", "--stop-time", "10", "--out", str(tmp_path / "out")]) == 2
    assert "--stop-time 10: at least 15 s" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.fixture
def pooled(monkeypatch) -> list[str]:
    """The run ids that went through the run processes; a run in this process fails the test."""
    sent: list[str] = []
    lock = threading.Lock()
    run = pool.ProcessPool.run

    def counted(self, task, identities):
        with lock:
            sent.append(task.spec.run_id)
        return run(self, task, identities)

    def here(task):
        raise AssertionError(f"{task.spec.run_id} ran in the study's own process")

    monkeypatch.setattr(pool.ProcessPool, "run", counted)
    monkeypatch.setattr(runner, "perform", here)
    monkeypatch.setattr(pool, "perform", here)
    return sent


def test_realism_runs_in_run_processes_and_a_resumed_study_reruns_nothing(tmp_path, pooled, capsys) -> None:
    out = tmp_path / "realism"
    options = ["study", "realism", "--quick", "--stop-time", "20", "--workers", "2", "--no-plots", "--out", str(out)]
    assert main(options) in (0, 1)              # 1: a target missed in 20 s; the table is written either way
    planned = {f"{c}.{r}" for c, r in [("adaptive_scale_0.5", "seed0"), ("adaptive_scale_0.5", "paper_ekf"),
                                       ("adaptive_scale_4", "seed0"), ("adaptive_scale_4", "paper_ekf"),
                                       ("dvl_current", "seed0"), ("dvl_current", "paper_ekf"),
                                       ("dvl_surge_drag_x2_sway_x0.5", "seed0"),
                                       ("dvl_surge_drag_x2_sway_x0.5", "paper_ekf"), ("realistic", "seed0"),
                                       ("realistic", "seed1"), ("realistic", "paper_ekf"), ("paper", "seed0")]}
    assert sorted(pooled) == sorted(planned)
    assert {p.name for p in (out / "runs").iterdir()} == planned
    assert all((out / "runs" / r / "outcome.json").is_file() and (out / "runs" / r / "arrays.npz").is_file()
               for r in planned)
    summary = json.loads((out / "summary.json").read_text())
    assert [c["case"] for c in summary["cases"]] == ["adaptive_scale_0.5", "adaptive_scale_4", "dvl_current",
                                                   "dvl_surge_drag_x2_sway_x0.5", "realistic", "paper"]
    assert summary["stop_time_s"] == 20.0 and [c["seeds"] for c in summary["cases"]] == [1, 1, 1, 1, 2, 1]
    realistic = summary["cases"][4]["consistency"]          # per instant, over the case's two seeds
    assert realistic["runs"] == 2 and realistic["nees"]["instants"] == 2000
    assert abs(sum(realistic["nees"][k] for k in ("inside", "above", "below")) - 1.0) < 1e-12
    assert realistic["nis_per_sensor"]["gyro"]["dimension"] == 3      # the gyro alone between AHRS samples
    tables = {name: (out / name).read_bytes() for name in ("summary.json", "table.md")}
    stamps = {r: (out / "runs" / r / "outcome.json").stat().st_mtime_ns for r in planned}
    capsys.readouterr()
    pooled.clear()
    assert main(options + ["--resume"]) in (0, 1)
    assert pooled == []
    assert {name: (out / name).read_bytes() for name in tables} == tables
    assert {r: (out / "runs" / r / "outcome.json").stat().st_mtime_ns for r in planned} == stamps
    assert f"{out / 'table.md'}: 12 runs" in capsys.readouterr().out


def test_a_named_study_gives_the_tables_of_the_same_sweep(tmp_path, capsys) -> None:
    common = ["--seeds", "2", "--stop-time", "2", "--workers", "2", "--no-plots"]
    assert main(["study", "montecarlo", *common, "--out", str(tmp_path / "study")]) == 0
    assert main(["sweep", "--grid", "plant.hydro_scale=0.5,1,2,4", "--grid", "controller=smc,pd", *common,
                 "--out", str(tmp_path / "sweep")]) == 0
    for name in ("table.csv", "table.md", "summary.csv", "summary.md"):
        assert (tmp_path / "study" / name).read_bytes() == (tmp_path / "sweep" / name).read_bytes()
    capsys.readouterr()
    assert main(["study", "montecarlo", *common, "--resume", "--out", str(tmp_path / "study")]) == 0
    summary = capsys.readouterr().out      # 2 s runs have not settled: each is counted as off the path
    assert "16 runs, 0 failed" in summary and "16 kept from before" in summary, summary
    assert (tmp_path / "study" / "table.csv").read_bytes() == (tmp_path / "sweep" / "table.csv").read_bytes()


def _without_timing(path: Path) -> dict:
    """metrics.json but what depends on the machine or the command; a study's runs record
    what made them in the study's sweep.json, not in each run's ``provenance``."""
    return {k: v for k, v in json.loads(path.read_text()).items()
            if k not in ("command", "wall_time_s", "provenance")}


def test_the_missions_write_what_subjugator_run_writes_locally_and_on_dask(tmp_path) -> None:
    from distributed import LocalCluster

    from helpers import subjugator

    assert main(["study", "missions", "--stop-time", "2", "--workers", "2", "--out", str(tmp_path / "local")]) == 0
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cluster:
        assert main(["study", "missions", "--stop-time", "2", "--no-plots", "--scheduler", cluster.scheduler_address,
                     "--out", str(tmp_path / "dask")]) == 0
    done = subjugator("run", "--system", "systems/survey.ssd", "--stop-time", "2", "--format", "parquet",
                      "--output-interval", "0.1", "--out", str(tmp_path / "run"))
    assert done.returncode == 0, done.stderr
    for mission in ("square", "station_keeping", "steps", "survey"):
        local, dask = tmp_path / "local" / mission, tmp_path / "dask" / mission
        assert {"metrics.json", "timeseries.parquet", "fig4_position.png", "path_xy.png"} <= {
            p.name for p in local.iterdir()}
        assert _without_timing(local / "metrics.json") == _without_timing(dask / "metrics.json")
        assert (local / "timeseries.parquet").read_bytes() == (dask / "timeseries.parquet").read_bytes()
    survey = tmp_path / "local" / "survey"
    assert _without_timing(survey / "metrics.json") == _without_timing(tmp_path / "run" / "metrics.json")
    import pyarrow.parquet as pq      # the values; the run's file also carries its provenance as metadata
    study_series, run_series = (pq.read_table(p / "timeseries.parquet") for p in (survey, tmp_path / "run"))
    assert study_series.column_names == run_series.column_names
    assert study_series.equals(run_series.replace_schema_metadata(None).cast(study_series.schema))
    assert sorted(p.name for p in survey.glob("*.png")) == sorted(p.name for p in (tmp_path / "run").glob("*.png"))

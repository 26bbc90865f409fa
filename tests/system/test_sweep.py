"""``subjugator sweep``: rows in grid order, failed runs as rows, identical tables
from every executor (and from one ``subjugator run`` process per run), the
Monte-Carlo summary, the pre-launch check, crashes, --resume and Ctrl-C (issues 15
and 16).  Runs are a few seconds long and run in the sweep's run processes, so this
process instantiates no FMU (the pre-launch check only reads their descriptions)."""
from __future__ import annotations

import csv
import json
import statistics
from pathlib import Path

import numpy as np
import pytest

from subjugator.build.fmus import FMU_SOURCES, build_fmu
from subjugator.cli.main import main
from subjugator.studies.tables import METRICS

STOP = "2"
#: Runs of STOP seconds end before the vehicle settles: the tests that are not about the
#: tracking do not judge it (a run that never settles is not ok, whatever its length).
UNJUDGED = ("--tracking-bound", "inf")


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
    assert main(["sweep", "--stop-time", STOP, *UNJUDGED, "--fmu-dir", str(controllers), "--no-plots",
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
    assert [(r["controller"], r["*.seed"], r["status"]) for r in rows] == [
        ("pd", "0", "ok"), ("pd", "1", "ok")]
    with open(tmp_path / "summary.csv", newline="", encoding="utf-8") as handle:
        summary = list(csv.DictReader(handle))
    assert len(summary) == 1 and summary[0]["runs"] == "2" and summary[0]["failed"] == "0"
    values = [float(r["ekf_xy_error_rms_m"]) for r in rows]
    assert values[0] != values[1]               # the seeds draw different sensor noise
    assert float(summary[0]["ekf_xy_error_rms_m_mean"]) == pytest.approx(statistics.fmean(values))
    assert float(summary[0]["ekf_xy_error_rms_m_std"]) == pytest.approx(statistics.stdev(values))


def test_a_run_that_loses_the_path_is_not_ok_but_counts_in_the_summary(tmp_path, controllers, capsys) -> None:
    """As `subjugator run` says it (status tracking_lost, its one line), but a complete run:
    its metrics are in the summary's statistics, --resume keeps it, the exit status is 0."""
    bound = ["--tracking-bound", "0.001"]      # 1 mm: the loop's error after settling exceeds it
    options = ["--stop-time", "15", "--grid", "controller=smc", "--seeds", "2", "--workers", "2", *bound]
    assert main(["sweep", "--fmu-dir", str(controllers), "--no-plots", "--out", str(tmp_path), *options]) == 0
    assert "2 runs, 0 failed, 2 lost the path" in capsys.readouterr().out
    rows = read(tmp_path)
    assert [r["status"] for r in rows] == ["tracking_lost", "tracking_lost"]
    assert all(r["reason"].startswith("tracking lost: true position error ") and "bound 0.001 m" in r["reason"]
               for r in rows)
    record = json.loads((tmp_path / "runs" / "r0000" / "metrics.json").read_text())
    assert record["status"] == "tracking_lost" and "--tracking-bound 0.001" in record["command"]
    with open(tmp_path / "summary.csv", newline="", encoding="utf-8") as handle:
        summary = list(csv.DictReader(handle))
    assert (summary[0]["runs"], summary[0]["failed"], summary[0]["tracking_lost"]) == ("2", "0", "2")
    assert summary[0]["iae_m_s_n"] == "2"
    assert json.loads((tmp_path / "sweep.json").read_text())["tracking_lost"] == 2
    assert main(["sweep", "--fmu-dir", str(controllers), "--no-plots", "--out", str(tmp_path), *options,
                 "--resume"]) == 0
    assert "2 kept from before" in capsys.readouterr().out
    assert read(tmp_path) == rows
    assert main(["sweep", "--grid", "controller=smc", "--tracking-bound", "-1", "--out", str(tmp_path)]) == 2


def test_a_malformed_grid_is_a_clear_error(tmp_path, controllers, capsys) -> None:
    code = main(["sweep", "--grid", "plant.hydro_scale", "--out", str(tmp_path)])
    assert code == 2
    assert "expected NAME=V1,V2" in capsys.readouterr().err


def test_algorithm_reaches_every_run(tmp_path, controllers) -> None:
    rows = sweep(tmp_path, controllers, "--grid", "controller=smc", "--algorithm", "jacobi", "--workers", "1")
    assert [r["status"] for r in rows] == ["ok"]
    assert json.loads((tmp_path / "runs" / "r0000" / "metrics.json").read_text())["algorithm"] == "jacobi"


def test_same_table_as_one_subjugator_run_process_per_run(grid_runs, tmp_path, controllers) -> None:
    """Sweeps once ran `subjugator run` per run and read its files
    back: the same rows, built that way, give the same table.csv bytes."""
    from subjugator.studies.grid import parse_grid, plan
    from subjugator.studies.run_summary import PATH_COLUMNS, path_metrics
    from subjugator.studies.runner import RUN_METRICS
    from subjugator.studies.tables import _cell
    from helpers import subjugator

    specs = plan(parse_grid(["plant.hydro_scale=-1,1", "controller=smc"]), None, fmu_dir=controllers,
                 fixed=[], keep=[])
    rows = read(grid_runs["one"])
    expected = {}
    for spec in specs:
        out = tmp_path / spec.run_id
        words = ["run", "--stop-time", STOP, *UNJUDGED, "--no-plots", "--out", str(out)]
        words += [w for name, value in spec.parameters for w in ("--set", f"{name}={value}")]
        words += [w for name, path in spec.replacements for w in ("--replace", f"{name}={path}")]
        subjugator(*words)
        recorded = json.loads((out / "metrics.json").read_text())
        metrics = {k: recorded.get(k) for k in RUN_METRICS}
        series = out / "timeseries.csv"
        if series.is_file():
            header = series.read_text().split("\n", 1)[0].split(",")
            data = np.loadtxt(series, delimiter=",", skiprows=1, ndmin=2)
            metrics.update(path_metrics({n: data[:, header.index(n)] for n in PATH_COLUMNS if n in header}))
        expected[spec.settings[0][1]] = [_cell(metrics.get(m)) for m in METRICS]
    for row in rows:
        if row["controller"] == "smc":
            assert [row[m] for m in METRICS] == expected[row["plant.hydro_scale"]]


def test_reused_and_fresh_processes_give_the_same_bytes(grid_runs, tmp_path, controllers) -> None:
    grid = ["--grid", "plant.hydro_scale=-1,1", "--grid", "controller=smc,/nonexistent/ctrl.fmu"]
    sweep(tmp_path, controllers, *grid, "--workers", "2", "--runs-per-process", "1", code=1)
    assert (tmp_path / "table.csv").read_bytes() == (grid_runs["one"] / "table.csv").read_bytes()


def test_a_misspelled_name_is_refused_before_anything_runs(tmp_path, controllers, capsys) -> None:
    code = main(["sweep", "--grid", "plant.hydro_scal=1,2", "--grid", "controller=smc,pd",
                 "--fmu-dir", str(controllers), "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "plant has no parameter 'hydro_scal'" in err[0]
    assert not (tmp_path / "out").exists()
    code = main(["sweep", "--grid", "controller=smc,pd", "--set", "controller.k_p=1",
                 "--fmu-dir", str(controllers), "--out", str(tmp_path / "out")])
    assert code == 2 and "no parameter 'k_p'" in capsys.readouterr().err


@pytest.fixture(scope="module")
def stand_ins(tmp_path_factory, paper_system) -> Path:
    """The paper's graph of stand-in FMUs (orchestration/build/stand_ins.py)."""
    from subjugator.build.stand_ins import build_stand_in_system
    from subjugator.ssp import read_ssd
    return build_stand_in_system(read_ssd(paper_system), tmp_path_factory.mktemp("stand_ins"))


def test_a_crashed_run_is_a_row_and_the_runs_after_it_get_a_fresh_process(tmp_path, stand_ins) -> None:
    code = main(["sweep", "--system", str(stand_ins), "--grid", "guidance.abort_at_s=-1,0.05,-2,-3",
                 "--stop-time", "0.2", *UNJUDGED, "--workers", "1", "--no-plots", "--out", str(tmp_path)])
    rows = read(tmp_path)
    assert code == 1
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "ok"]
    assert rows[1]["reason"].startswith("the run's process died (SIGSEGV)")
    assert "Fatal Python error: Segmentation fault" in (tmp_path / "runs" / "r0001" / "stderr.txt").read_text()


def test_resume_reruns_only_what_is_missing(tmp_path, controllers, capsys) -> None:
    grid = ("--grid", "plant.hydro_scale=1,2,3", "--workers", "2")
    sweep(tmp_path, controllers, *grid)
    reference = (tmp_path / "table.csv").read_bytes()
    (tmp_path / "runs" / "r0001" / "outcome.json").unlink()
    kept = (tmp_path / "runs" / "r0002" / "outcome.json").stat().st_mtime_ns
    capsys.readouterr()
    sweep(tmp_path, controllers, *grid, "--resume")
    assert "2 kept from before" in capsys.readouterr().out
    assert (tmp_path / "table.csv").read_bytes() == reference
    assert (tmp_path / "runs" / "r0002" / "outcome.json").stat().st_mtime_ns == kept
    assert (tmp_path / "runs" / "r0001" / "outcome.json").is_file()


def test_ctrl_c_writes_the_table_of_what_finished_and_resume_completes_it(tmp_path, controllers) -> None:
    import signal
    import subprocess
    import time

    from subjugator.process import subjugator_command
    from subjugator.paths import REPO

    command = subjugator_command("sweep", "--grid", "plant.hydro_scale=1,1.5,2,2.5,3,3.5", "--stop-time", "5",
                                 *UNJUDGED,
                                 "--fmu-dir", str(controllers), "--workers", "1", "--no-plots", "--out", str(tmp_path))
    sweep_process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not (tmp_path / "runs" / "r0000" / "outcome.json").is_file() and time.monotonic() < deadline:
        time.sleep(0.05)
    sweep_process.send_signal(signal.SIGINT)
    out, err = sweep_process.communicate(timeout=60)
    assert sweep_process.returncode == 130, err
    assert "interrupted" in err and "--resume" in err
    rows = read(tmp_path)
    assert rows[0]["status"] == "ok" and "interrupted" in {r["status"] for r in rows}
    done = subprocess.run(command + ["--resume"], cwd=REPO, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert [r["status"] for r in read(tmp_path)] == ["ok"] * 6


def _children_of(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc)."""
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            found.append(int(stat.parent.name))
    return found


def test_sigterm_ends_the_run_processes_as_ctrl_c_does(tmp_path, controllers) -> None:
    """A batch system cancels with SIGTERM: the sweep kills its run processes (they run in
    sessions of their own, so the signal does not reach them), writes the table of what
    finished and exits 130; no run process outlives it."""
    import signal
    import subprocess
    import time

    from subjugator.process import subjugator_command
    from subjugator.paths import REPO

    command = subjugator_command("sweep", "--grid", "plant.hydro_scale=1,1.25,1.5,1.75,2,2.5,3,3.5", "--stop-time",
                                 "300", *UNJUDGED, "--fmu-dir", str(controllers), "--workers", "2", "--no-plots",
                                 "--out", str(tmp_path))
    sweep_process = subprocess.Popen(command, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    children: list[int] = []
    while len(children) < 2 and time.monotonic() < deadline:
        time.sleep(0.1)
        children = _children_of(sweep_process.pid)
    assert len(children) == 2, "the sweep started no run processes"
    while not (tmp_path / "runs" / "r0000" / "outcome.json").is_file() and time.monotonic() < deadline:
        time.sleep(0.05)                              # the first run done, the next ones going (8 of 300 s)
    sweep_process.send_signal(signal.SIGTERM)
    out, err = sweep_process.communicate(timeout=60)
    assert sweep_process.returncode == 130, err
    assert "interrupted" in err
    deadline = time.monotonic() + 10
    alive = children
    while alive and time.monotonic() < deadline:
        time.sleep(0.1)
        alive = [pid for pid in children if Path(f"/proc/{pid}").exists()
                 and Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"]
    assert not alive, f"run processes {alive} outlived the sweep"
    assert {r["status"] for r in read(tmp_path)} <= {"ok", "interrupted"}


def test_a_kept_time_series_is_the_one_subjugator_run_writes(tmp_path, controllers) -> None:
    from helpers import subjugator

    sweep(tmp_path / "sweep", controllers, "--grid", "plant.hydro_scale=1,2", "--keep-timeseries",
          "plant.hydro_scale=2", "--workers", "1")
    assert not (tmp_path / "sweep" / "runs" / "r0000" / "timeseries.csv").exists()
    done = subjugator("run", "--stop-time", STOP, *UNJUDGED, "--set", "plant.hydro_scale=2", "--no-plots",
                      "--out", str(tmp_path / "run"))
    assert done.returncode == 0, done.stderr
    assert ((tmp_path / "sweep" / "runs" / "r0001" / "timeseries.csv").read_bytes()
            == (tmp_path / "run" / "timeseries.csv").read_bytes())


def test_a_run_process_is_replaced_before_it_would_load_another_fmu_under_a_known_identifier(tmp_path,
                                                                                             paper_system) -> None:
    """An FMU's Python modules are imported once per process: the same model identifier with
    other contents (a rebuilt or third-party FMU) must not run on the modules already loaded."""
    from subjugator.ssp import read_ssd
    from subjugator.studies.bundle import collect
    from subjugator.studies.grid import Experiment, parse_grid, plan
    from subjugator.studies.pool import ProcessPool

    system = read_ssd(paper_system)
    specs = plan(parse_grid(["plant.hydro_scale=1,2,3"]), None, fmu_dir=tmp_path, fixed=[], keep=[])
    bundle = collect(system, specs)
    pool = ProcessPool(1, tmp_path / "pool")
    pids = []
    try:
        for spec, controller_key in zip(specs, ("a", "a", "b")):
            experiment = Experiment(str(paper_system), stop_time=0.1, tracking_bound=float("inf"))
            task, identities = bundle.task(spec, experiment, "",
                                           lambda key: bundle.files[key])
            assert pool.run(task, {**identities, "SubjugatorSMC": controller_key}).status == "ok"
            pids.append(pool.every[0].process.pid)
    finally:
        pool.close()
    assert pids[0] == pids[1] != pids[2]

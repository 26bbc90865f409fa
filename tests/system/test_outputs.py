"""What `subjugator run` writes: which signals, how often, in which format, atomically,
replacing an earlier run's files, and metrics.json whatever happens once it runs (a
refusal before running writes nothing).  The runs here are shorter than the vehicle
takes to settle, so they do not judge the tracking (--tracking-bound inf)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
from helpers import subjugator

from subjugator.reports.files import read_timeseries


def _run(out: Path, *args: str):
    return subjugator("run", "--no-plots", "--stop-time", "2", "--tracking-bound", "inf", "--out", str(out), *args)


def test_parquet_at_an_output_interval_holds_the_full_rate_rows_it_keeps(tmp_path: Path) -> None:
    assert _run(tmp_path / "full").returncode == 0
    done = _run(tmp_path / "pq", "--format", "parquet", "--output-interval", "0.1")
    assert done.returncode == 0, done.stderr
    full = read_timeseries(tmp_path / "full" / "timeseries.csv")
    table = pq.read_table(tmp_path / "pq" / "timeseries.parquet")      # readable without our code
    assert table.column_names == full.columns and table.num_rows == 21
    assert np.array_equal(np.column_stack([c.to_numpy() for c in table.columns]), full.data[::10])
    # the metrics are computed at the full rate either way
    metrics = [json.loads((tmp_path / d / "metrics.json").read_text()) for d in ("full", "pq")]
    assert metrics[0]["iae_m_s"] == metrics[1]["iae_m_s"]


def test_the_default_output_of_the_paper_run_is_compact_parquet_every_tenth_of_a_second(tmp_path: Path) -> None:
    """The 300 s scenario without options: at most 5 MB, one row per 0.1 s, metrics at every step."""
    done = subjugator_command_line(tmp_path)
    assert done.returncode == 0, done.stderr
    assert not (tmp_path / "timeseries.csv").exists()
    path = tmp_path / "timeseries.parquet"
    assert path.stat().st_size <= 5_000_000
    time = pq.read_table(path, columns=["time"]).column("time").to_numpy()
    assert len(time) == 3001 and np.allclose(np.diff(time), 0.1)
    assert json.loads((tmp_path / "metrics.json").read_text())["steps"] == 30000


def subjugator_command_line(out: Path):
    """``subjugator run`` exactly as a user types it (no test defaults added)."""
    import subprocess
    from subjugator.paths import REPO
    from subjugator.process import subjugator_command
    return subprocess.run(subjugator_command("run", "--no-plots", "--out", str(out)), cwd=REPO,
                          capture_output=True, text=True, timeout=300)


def test_record_writes_only_the_matching_signals(tmp_path: Path) -> None:
    done = _run(tmp_path, "--record", "plant.x,plant.y", "--record", "guidance.*_d")
    assert done.returncode == 0, done.stderr
    columns = (tmp_path / "timeseries.csv").read_text().split("\n", 1)[0].split(",")
    assert columns == ["time", "guidance.x_d", "guidance.y_d", "guidance.z_d", "guidance.roll_d",
                       "guidance.pitch_d", "guidance.yaw_d", "plant.x", "plant.y"]


def test_a_bad_record_or_interval_is_refused_before_the_run_and_nothing_written(tmp_path: Path) -> None:
    done = _run(tmp_path / "record", "--record", "plant.depth")
    assert done.returncode == 2 and done.stderr.startswith("subjugator run: record plant.depth: no such")
    assert not (tmp_path / "record").exists()
    done = _run(tmp_path / "interval", "--output-interval", "0.015")
    assert done.returncode == 2
    assert "output interval 0.015 s must be a whole multiple of the communication step 0.01 s" in done.stderr
    assert not (tmp_path / "interval").exists()


def test_a_new_run_replaces_the_files_of_an_earlier_one(tmp_path: Path) -> None:
    (tmp_path / "fig4_position.png").write_bytes(b"stale")
    (tmp_path / "timeseries.parquet").write_bytes(b"stale")
    (tmp_path / "notes.txt").write_text("mine")
    assert _run(tmp_path, "--force").returncode == 0
    assert not (tmp_path / "fig4_position.png").exists() and not (tmp_path / "timeseries.parquet").exists()
    assert (tmp_path / "notes.txt").read_text() == "mine"                # only the toolkit's own files
    assert not list(tmp_path.glob(".*.partial"))


def test_plot_and_compare_runs_on_disk(tmp_path: Path) -> None:
    for name, extra in (("smc", ()), ("pd", ("--replace", "controller=pd"))):
        assert _run(tmp_path / name, "--format", "parquet", *extra).returncode == 0
    done = subjugator("plot", str(tmp_path / "pd"))
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "pd" / "fig4_position.png").stat().st_size > 10_000
    done = subjugator("compare", str(tmp_path / "smc"), str(tmp_path / "pd"), "--label", "SMC", "--label", "PD",
                      "--out", str(tmp_path / "cmp"))
    assert done.returncode == 0, done.stderr
    table = (tmp_path / "cmp" / "compare.md").read_text().splitlines()
    assert table[0].startswith("| run | settling, s |") and [r.split(" | ")[0] for r in table[2:]] == ["| SMC", "| PD"]
    assert (tmp_path / "cmp" / "compare.png").stat().st_size > 10_000
    compared = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert set(compared["metrics"]) == {"SMC", "PD"}


def test_version_and_examples() -> None:
    done = subjugator("--version")
    assert done.returncode == 0 and done.stdout.startswith("subjugator ")
    assert "examples:" in subjugator("--help").stdout


def test_every_command_has_help_with_an_example() -> None:
    commands = ("build", "systems", "interfaces", "run", "paper", "sweep", "plot", "compare", "libcosim",
                "ssp-package", "ssp-tools", "hil-serve")
    for command in commands:
        done = subjugator(command, "--help")
        assert done.returncode == 0 and "example" in done.stdout, command

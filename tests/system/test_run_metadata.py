"""What a run records about itself: after Ctrl-C the steps run and the rows kept, the
requested and the reached stop time; in metrics.json the system file and its SHA-256,
the seeds, the overrides, the replaced blocks, the toolkit's version and git commit; in
the Parquet schema each column's unit and meaning and the run's metadata; and the API's
DataFrame, pandas being an optional extra."""
from __future__ import annotations

import hashlib
import json
import re
import signal
import subprocess
import sys
import time
import tomllib
from importlib.metadata import version
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from helpers import subjugator
from subjugator.paths import PAPER_SYSTEM, REPO, FMU_DIRECTORY
from subjugator.process import subjugator_command


def _has_loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except OSError:
        return False


def test_ctrl_c_says_the_steps_run_the_rows_kept_and_keeps_the_requested_stop_time(tmp_path: Path) -> None:
    out = tmp_path / "interrupted"
    process = subprocess.Popen(subjugator_command("run", "--no-plots", "--real-time", "4", "--out", str(out)),
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    deadline = time.monotonic() + 60
    while not _has_loaded(process.pid, "SubjugatorEKF.so") and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(2.0)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    (line,) = stderr.splitlines()
    match = re.fullmatch(r"subjugator run: failed: interrupted \(SIGINT\) at t = ([0-9.]+) s; (\d+) steps run, "
                         r"(\d+) rows kept in (.*)/timeseries\.parquet \(one row every 0\.1 s and the last\)", line)
    assert match, line
    t, steps, rows = float(match.group(1)), int(match.group(2)), int(match.group(3))
    table = pq.read_table(out / "timeseries.parquet")
    assert table.num_rows == rows and rows < steps and steps == round(t / 0.01)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "interrupted"
    assert metrics["stop_time_s"] == 300.0 and metrics["reached_time_s"] == pytest.approx(t)


def _git_commit() -> str:
    return subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True, text=True).stdout.strip()


def test_metrics_name_the_system_seeds_overrides_replacements_and_toolkit(tmp_path: Path) -> None:
    done = subjugator("run", "--stop-time", "1", "--no-plots", "--tracking-bound", "inf", "--format", "parquet",
                      "--set", "plant.hydro_scale=0.6", "--set", "plant.seed=7", "--replace", "controller=pd",
                      "--out", str(tmp_path))
    assert done.returncode == 0, done.stderr
    provenance = json.loads((tmp_path / "metrics.json").read_text())["provenance"]
    assert provenance["system_file"] == str(PAPER_SYSTEM)
    assert provenance["system_file_sha256"] == hashlib.sha256(PAPER_SYSTEM.read_bytes()).hexdigest()
    assert provenance["seeds"] == {"plant.seed": 7}
    assert provenance["parameters"] == {"plant.hydro_scale": "0.6", "plant.seed": "7"}
    pd_fmu = (FMU_DIRECTORY / "SubjugatorPD.fmu").resolve()
    assert provenance["replaced"] == {"controller": {"fmu": str(pd_fmu),
                                                     "sha256": hashlib.sha256(pd_fmu.read_bytes()).hexdigest()}}
    assert provenance["toolkit_version"] == version("subjugator-fmi")
    assert provenance["git_commit"] == _git_commit() and len(provenance["git_commit"]) == 40
    assert provenance["stop_time_s"] == 1.0 and provenance["step_size_s"] == 0.01

    schema = pq.read_schema(tmp_path / "timeseries.parquet")
    assert json.loads(schema.metadata[b"subjugator.run"])["provenance"] == provenance
    fields = {name: schema.field(name).metadata for name in schema.names}
    assert fields["time"] == {b"unit": b"s", b"description": b"simulation time"}
    assert fields["plant.x"][b"unit"] == b"m" and fields["plant.x"][b"description"] == b"true north position (NED)"
    assert fields["plant.x"][b"frame"] == b"NED world"


def test_git_missing_is_no_error(tmp_path: Path) -> None:
    """Without git on PATH the run records no commit, and says nothing about it."""
    code = ("import os, json; os.environ['PATH'] = '/nonexistent';"
            "from subjugator.reports.provenance import git_commit; print(json.dumps(git_commit()))")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and json.loads(done.stdout) is None and not done.stderr, done.stderr


def test_pandas_is_an_optional_extra_also_in_the_test_extra() -> None:
    project = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    (pin,) = [p for p in extras["pandas"] if p.startswith("pandas")]
    assert re.fullmatch(r"pandas==\d+\.\d+\.\d+", pin) and pin in extras["test"]
    assert not any(d.startswith("pandas") for d in project["dependencies"])


def test_to_dataframe_gives_a_frame_indexed_by_time_and_says_how_to_install_pandas() -> None:
    code = ("from subjugator import api; run = api.simulate('paper', stop_time=0.5);"
            "frame = run.to_dataframe(); print(frame.index.name, len(frame), frame['plant.x'].iloc[-1] == run['plant.x'][-1])")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.split() == ["time", "51", "True"], done.stderr
    missing = ("import sys; sys.modules['pandas'] = None; from subjugator import api;"
               "run = api.simulate('paper', stop_time=0.1)\n"
               "try:\n    run.to_dataframe()\nexcept ImportError as error:\n    print(error)")
    done = subprocess.run([sys.executable, "-c", missing], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ("Run.to_dataframe needs pandas, an optional extra of the toolkit: "
                                   "pip install 'subjugator-fmi[pandas]'")

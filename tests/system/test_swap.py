"""Swapping a block with `subjugator run --replace`.

The swaps run on copies of the system files in a temporary tree whose
build/fmus has every FMU except the controller. The system's own controller
source therefore does not exist, and a run that closes the loop must have
used the replacement file. Each CLI invocation runs in its own process.
30 s of simulated time (3000 steps at 10 ms) takes about 4 s of wall time on an idle machine.
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from fmpy import read_model_description

from subjugator.ssp import read_ssd
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM, REPO, SYSTEMS_DIRECTORY
from subjugator.process import subjugator_command
from helpers import with_full_rate_csv

STOP_TIME = "30"   # settled by 8-11 s; 30 s leaves 20 s on the circle
ON_THE_CIRCLE_M = 0.5


def subjugator(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(subjugator_command(*with_full_rate_csv(args)), cwd=REPO,
                          capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def tree(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """systems/*.ssd next to a build/fmus without the controller, and the controller elsewhere."""
    root = tmp_path_factory.mktemp("swap")
    (root / "systems").mkdir()
    (root / "build" / "fmus").mkdir(parents=True)
    for name in ("paper.ssd", "truth_feedback.ssd"):
        shutil.copy(SYSTEMS_DIRECTORY / name, root / "systems" / name)
    for name in ("SubjugatorGuidance", "SubjugatorPlant", "SubjugatorEKF"):
        shutil.copy(FMU_DIRECTORY / f"{name}.fmu", root / "build" / "fmus" / f"{name}.fmu")
    (root / "elsewhere").mkdir()
    shutil.copy(FMU_DIRECTORY / "SubjugatorSMC.fmu", root / "elsewhere" / "third_party_controller.fmu")
    return root


def _metrics(out: Path) -> dict:
    return json.loads((out / "metrics.json").read_text())


def test_without_the_replacement_the_copied_system_has_no_controller(tree: Path) -> None:
    done = subjugator("run", "--system", str(tree / "systems" / "paper.ssd"), "--stop-time", "1",
                      "--no-plots", "--out", str(tree / "no_swap"))
    assert done.returncode != 0
    assert "controller" in done.stderr and "does not exist" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


def test_swapped_controller_file_closes_the_loop(tree: Path) -> None:
    out = tree / "swap_paper"
    done = subjugator("run", "--system", str(tree / "systems" / "paper.ssd"),
                      "--replace", f"controller={tree / 'elsewhere' / 'third_party_controller.fmu'}",
                      "--stop-time", STOP_TIME, "--no-plots", "--out", str(out))
    assert done.returncode == 0, done.stderr
    metrics = _metrics(out)
    assert metrics["status"] == "ok" and metrics["steps"] == 3000
    assert metrics["order"] == ["guidance", "controller", "plant", "estimator"]
    assert metrics["final_position_error_m"] < ON_THE_CIRCLE_M, metrics
    assert metrics["settling_time_s"] is not None and metrics["settling_time_s"] <= 11.0, metrics
    assert metrics["max_abs_thrust_N"] <= 107.0


def test_truth_feedback_system_with_a_swapped_controller(tree: Path) -> None:
    out = tree / "swap_truth"
    done = subjugator("run", "--system", str(tree / "systems" / "truth_feedback.ssd"),
                      "--replace", f"controller={tree / 'elsewhere' / 'third_party_controller.fmu'}",
                      "--stop-time", STOP_TIME, "--no-plots", "--out", str(out))
    assert done.returncode == 0, done.stderr
    metrics = _metrics(out)
    assert metrics["status"] == "ok"
    assert metrics["order"] == ["guidance", "controller", "plant"]   # no estimator in the loop
    assert "ekf_xy_error_rms_m" not in metrics
    assert metrics["final_position_error_m"] < ON_THE_CIRCLE_M, metrics


def test_pd_baseline_is_a_drop_in_controller(tree: Path) -> None:
    """The PD FMU of eq 16 replaces the SMC by its file alone and reaches the circle."""
    out = tree / "swap_pd"
    done = subjugator("run", "--system", str(tree / "systems" / "paper.ssd"),
                      "--replace", f"controller={FMU_DIRECTORY / 'SubjugatorPD.fmu'}",
                      "--stop-time", STOP_TIME, "--no-plots", "--out", str(out))
    assert done.returncode == 0, done.stderr
    metrics = _metrics(out)
    assert metrics["status"] == "ok"
    assert metrics["order"] == ["guidance", "controller", "plant", "estimator"]
    assert metrics["final_position_error_m"] < ON_THE_CIRCLE_M, metrics
    assert metrics["max_abs_thrust_N"] <= 107.0


def _offending(replacement: Path) -> dict[str, str]:
    """Each controller connector of the paper's system that the replacement lacks or gets wrong."""
    variables = {v.name: v for v in read_model_description(str(replacement), validate=False).modelVariables}
    wanted: dict[str, str] = {}
    for c in read_ssd(PAPER_SYSTEM).connections:
        if c.end_element == "controller":
            wanted[c.end_connector] = "input"
        if c.start_element == "controller":
            wanted[c.start_connector] = "output"
    return {name: ("missing" if name not in variables else variables[name].causality)
            for name, kind in wanted.items()
            if name not in variables or variables[name].causality != kind}


@pytest.mark.parametrize("impostor", ["SubjugatorGuidance", "SubjugatorPlant"])
def test_a_replacement_without_the_connectors_is_refused(tree: Path, impostor: str) -> None:
    replacement = FMU_DIRECTORY / f"{impostor}.fmu"
    offending = _offending(replacement)
    assert len(offending) >= 30          # the reference, the state and the six forces
    out = tree / f"refused_{impostor}"
    done = subjugator("run", "--replace", f"controller={replacement}", "--stop-time", STOP_TIME,
                      "--no-plots", "--out", str(out))
    assert done.returncode != 0
    assert "Traceback" not in done.stderr, done.stderr
    assert not (out / "timeseries.csv").exists(), "refused before the first step"
    # a short line first: which role the FMU looks like, how many problems, the first few
    role = {"SubjugatorGuidance": "guidance", "SubjugatorPlant": "plant"}[impostor]
    line = done.stderr.strip()
    assert "\n" not in line and len(line) < 600, line
    assert f"it looks like a {role}, not a controller ({len(offending)} connector problems)" in line, line
    assert line.endswith("(every problem: the same command with --check)") and not out.exists(), line
    # then the details: every offending connector, one a line, from --check
    checked = subjugator("run", "--replace", f"controller={replacement}", "--stop-time", STOP_TIME, "--check")
    details = checked.stdout.splitlines()
    assert checked.returncode == 2 and checked.stderr.strip() == line.removesuffix(
        " (every problem: the same command with --check)"), checked.stderr
    assert len(details) == len(offending)
    unnamed = [name for name in offending
               if not any(re.search(rf"(?<!\w){re.escape(name)}(?!\w)", d) for d in details)]
    assert not unnamed, f"the refusal does not name {unnamed}: {details}"

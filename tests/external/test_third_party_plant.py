"""A plant written by a third party from docs/interfaces.md alone (tests/external/third_party/)
replaces ours: the master needs only what the system connects, drops the bindings of
parameters the plant lacks with a notice, and reports metrics it cannot compute as
unavailable."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from helpers import subjugator
from pythonfmu.builder import FmuBuilder

from orchestration.reports.metrics import ACTUATOR_METRICS

SOURCE = Path(__file__).resolve().parent / "third_party" / "third_party_plant.py"


@pytest.fixture(scope="module")
def third_party_plant(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("third_party")
    script = Path(shutil.copy(SOURCE, work / SOURCE.name))
    FmuBuilder.build_FMU(script, dest=work)
    return work / "ThirdPartyPlant.fmu"


def _run(out: Path, plant: Path, *args: str) -> tuple[object, dict]:
    done = subjugator("run", "--no-plots", "--stop-time", "60", "--replace", f"plant={plant}",
                      "--out", str(out), *args)
    metrics = json.loads((out / "metrics.json").read_text())
    return done, metrics


def test_the_third_party_plant_flies_the_circle_with_the_true_state(third_party_plant, tmp_path) -> None:
    done, metrics = _run(tmp_path, third_party_plant, "--system", "systems/truth_feedback.ssd")
    assert done.returncode == 0, done.stderr
    notice = ("subjugator run: notice: component 'plant': the replacement has no parameter hydro_scale, "
              "seed; the system file's bindings of them are dropped")
    assert notice in done.stderr.splitlines(), done.stderr
    assert metrics["notices"] == [notice.removeprefix("subjugator run: notice: ")]
    applied = "needs " + ", ".join(f"plant.applied_{m}" for m in ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB"))
    assert metrics["unavailable"] == {name: applied for name in ACTUATOR_METRICS}
    assert "thrust_total_variation_N_per_s" in ACTUATOR_METRICS and "motor_reversals_whole_run" in ACTUATOR_METRICS
    # another model, the same controller: it settles within the first lap (about 29 s here
    # against 7 s on our own plant: the Coriolis terms and the surge drag slow the approach)
    # and then holds the circle
    assert metrics["settling_time_s"] is not None
    assert metrics["final_position_error_m"] < 0.05


def test_the_third_party_plant_runs_under_the_ekf_loop(third_party_plant, tmp_path) -> None:
    """With the paper's EKF, which assumes our model, the loop runs but tracks worse (issue 12)."""
    done, metrics = _run(tmp_path, third_party_plant)
    assert done.returncode == 0, done.stderr
    assert metrics["status"] == "ok" and metrics["steps"] == 6000


def test_strict_bindings_refuse_what_the_replacement_lacks(third_party_plant, tmp_path) -> None:
    done, metrics = _run(tmp_path, third_party_plant, "--strict-bindings")
    assert done.returncode == 2
    assert "parameter binding plant.hydro_scale: the FMU has no such variable" in done.stderr
    assert metrics["status"] == "failed"

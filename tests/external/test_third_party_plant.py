"""A plant written by a third party from docs/interfaces.md alone (tests/external/third_party/)
replaces ours: the master needs only what the system connects, drops the bindings of
parameters the plant lacks with a notice, and reports metrics it cannot compute as
unavailable."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import subjugator
from pythonfmu.builder import FmuBuilder

from subjugator.reports.metrics import ACTUATOR_METRICS

SOURCE = Path(__file__).resolve().parent / "third_party" / "third_party_plant.py"


@pytest.fixture(scope="module")
def third_party_plant(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("third_party")
    script = Path(shutil.copy(SOURCE, work / SOURCE.name))
    FmuBuilder.build_FMU(script, dest=work)
    return work / "ThirdPartyPlant.fmu"


def _run(out: Path, plant: Path, *args: str, stop_time: float = 60.0) -> tuple[object, dict]:
    done = subjugator("run", "--no-plots", "--stop-time", f"{stop_time:g}", "--replace", f"plant={plant}",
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
    """With the paper's EKF, which assumes our model, the loop runs but tracks worse: in these
    60 s the true position error never stays below 0.5 m (0.77 m at the end), so the run is
    complete but not ok (status tracking_lost, exit 4)."""
    done, metrics = _run(tmp_path, third_party_plant)
    assert done.returncode == 4, done.stderr
    assert metrics["status"] == "tracking_lost" and metrics["steps"] == 6000
    assert metrics["settling_time_s"] is None and 0.5 < metrics["final_position_error_m"] < 1.0


def test_strict_bindings_refuse_what_the_replacement_lacks(third_party_plant, tmp_path) -> None:
    done = subjugator("run", "--no-plots", "--stop-time", "60", "--replace", f"plant={third_party_plant}",
                      "--strict-bindings", "--out", str(tmp_path / "refused"))
    assert done.returncode == 2
    assert "parameter binding plant.hydro_scale: the FMU has no such variable" in done.stderr
    assert not (tmp_path / "refused").exists()                 # refused before running: nothing written


#: chi2(2) at 0.9973: the x-y error inside its "3 sigma" ellipse.
CHI2_2_3SIGMA = 11.83


def test_the_adaptive_ekf_is_not_overconfident_on_the_third_party_plant(third_party_plant, tmp_path) -> None:
    """Without a DVL the plant's 25 % more surge drag and its Coriolis terms are not
    observable, so preset 0 cannot remove the error they cause; but its reported covariance
    must cover it (the surge and sway drag considered in P).  Without them, over these
    150 s: the x-y estimate error inside its 3-sigma ellipse 0 % of the time after 20 s,
    mean squared Mahalanobis distance 57 (2 if consistent); with them 87.5 % and 6.1."""
    done, metrics = _run(tmp_path, third_party_plant, "--replace", "estimator=adaptive", stop_time=150.0)
    # the vehicle does leave the path (the unchanged estimate of the 13-state filter), and the
    # run says so ...
    assert done.returncode == 4, done.stderr
    assert "subjugator run: tracking lost: the true position error never stayed below 0.5 m" in done.stderr
    # ... but the estimator's reported covariance now covers its error
    assert metrics["nees_covariance"] == "full" and metrics["nees_dim"] == 12
    csv = tmp_path / "timeseries.csv"
    names = csv.open().readline().strip().split(",")
    data = dict(zip(names, np.loadtxt(csv, delimiter=",", skiprows=1).T))
    error = np.stack([data["estimator.x"] - data["plant.x"], data["estimator.y"] - data["plant.y"]])
    sx, sy = np.sqrt(data["estimator.P_x"]), np.sqrt(data["estimator.P_y"])
    rho = data["estimator.rho_x_y"]
    # the squared Mahalanobis distance of the x-y error under the reported 2 x 2 covariance
    d2 = ((error[0] / sx) ** 2 - 2 * rho * error[0] * error[1] / (sx * sy) + (error[1] / sy) ** 2) / (1 - rho ** 2)
    settled = data["time"] >= 20.0
    assert np.mean(d2[settled] <= CHI2_2_3SIGMA) >= 0.85, np.mean(d2[settled] <= CHI2_2_3SIGMA)
    assert np.mean(d2[settled]) < 10.0, np.mean(d2[settled])
    # the mismatch is real: the vehicle does end up off the path by more than the twin's centimetres
    assert np.max(np.hypot(*error)[settled]) > 0.1

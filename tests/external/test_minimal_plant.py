"""A plant written to the minimal plant contract only (tests/minimal_plant/minimal_plant.py:
motor forces in, the twelve true states out; another model structure) flies in every
sensor system through ``--replace plant=``: the sensor FMUs give it the whole sensor suite."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from helpers import subjugator
from pythonfmu.builder import FmuBuilder

from subjugator.systems.plant_contract import REQUIRED_OUTPUTS

SOURCE = Path(__file__).resolve().parents[1] / "minimal_plant" / "minimal_plant.py"
SENSOR_SYSTEMS = ("adaptive", "dvl", "realistic", "usbl", "lbl")


@pytest.fixture(scope="module")
def minimal_plant(tmp_path_factory) -> Path:
    work = tmp_path_factory.mktemp("minimal_plant")
    FmuBuilder.build_FMU(Path(shutil.copy(SOURCE, work / SOURCE.name)), dest=work)
    return work / "MinimalContractPlant.fmu"


def test_the_minimal_plant_has_only_the_contracts_outputs(minimal_plant) -> None:
    from fmpy import read_model_description
    description = read_model_description(str(minimal_plant), validate=False)   # pythonfmu writes no InitialUnknowns
    outputs = {v.name for v in description.modelVariables if v.causality == "output"}
    assert outputs == set(REQUIRED_OUTPUTS)


#: Every sensor system with the plant's Coriolis terms on, and two with them off.
CASES = [(s, 1) for s in SENSOR_SYSTEMS] + [("dvl", 0), ("usbl", 0)]


@pytest.mark.parametrize(("system", "coriolis"), CASES)
def test_the_minimal_plant_flies_in_every_sensor_system(minimal_plant, tmp_path, system, coriolis) -> None:
    out = tmp_path / system
    done = subjugator("run", "--system", f"systems/{system}.ssd", "--replace", f"plant={minimal_plant}",
                      "--set", f"plant.coriolis={coriolis}", "--stop-time", "60", "--tracking-bound", "inf",
                      "--no-plots", "--out", str(out), timeout=1800)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["steps"] == 6000
    # the sensors read the plant's true state and the estimate follows it: at the end within 0.5 m with
    # a DVL or position fixes; dead reckoning (adaptive.ssd, preset 0 on another model) drifts
    bound = 2.0 if system == "adaptive" else 0.5
    assert metrics["ekf_xy_error_final_m"] < bound, metrics["ekf_xy_error_final_m"]
    assert np.isfinite(metrics["final_position_error_m"])

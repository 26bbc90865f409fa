"""The FMI 3.0 forms of our FMUs (build/fmus3/, orchestration/build/fmi3_fmus.py): fmpy
validates each, its description says what the FMI 2.0 one says, `fmpy simulate` runs each,
and one runs as its FMI 2.0 form does, bit for bit, under our master and under fmpy."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from helpers import assert_fmpy_finished, hil_board, ros2_node
from subjugator.paths import FMU3_DIRECTORY, FMU_DIRECTORY

NAMES = sorted(p.name for p in FMU_DIRECTORY.glob("*.fmu"))
#: fmpy's 3.0 type of each of our FMI 2.0 types.
TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "String": "String"}


def test_every_fmu_has_its_fmi3_form(fmu_directory, fmu3_directory) -> None:
    assert NAMES and sorted(p.name for p in fmu3_directory.glob("*.fmu")) == NAMES


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_validates_the_fmi3_fmu(fmu3_directory, name: str) -> None:
    assert validate_fmu(str(fmu3_directory / name)) == []
    description = read_model_description(str(fmu3_directory / name), validate=True,
                                         validate_variable_names=True, validate_model_structure=True)
    assert description.fmiVersion == "3.0" and description.coSimulation is not None


@pytest.mark.parametrize("name", NAMES)
def test_the_fmi3_description_says_what_the_fmi2_one_says(fmu_directory, fmu3_directory, name: str) -> None:
    fmi2 = read_model_description(str(fmu_directory / name))
    fmi3 = read_model_description(str(fmu3_directory / name))
    assert fmi3.guid == fmi2.guid and fmi3.modelName == fmi2.modelName
    assert fmi3.coSimulation.modelIdentifier == fmi2.coSimulation.modelIdentifier
    # fmpy reads FMI 3.0's canGetAndSetFMUState into the attribute of FMI 2.0's spelling
    assert fmi3.coSimulation.canGetAndSetFMUstate == fmi2.coSimulation.canGetAndSetFMUstate
    independent = [v for v in fmi3.modelVariables if v.causality == "independent"]
    assert [v.name for v in independent] == ["time"]
    # a sampling clock is FMI 3.0's only (test_clocked_sensors.py); the outputs it clocks are discrete
    ours = [v for v in fmi3.modelVariables if v.causality != "independent" and v.type != "Clock"]
    assert [v.name for v in ours] == [v.name for v in fmi2.modelVariables]
    for old, new in zip(fmi2.modelVariables, ours):
        assert (new.type, new.valueReference, new.causality, new.variability, new.initial, new.unit,
                new.start, new.min, new.max, new.description) == \
               (TYPES[old.type], old.valueReference, old.causality,
                "discrete" if new.clocks else old.variability, old.initial, old.unit,
                old.start, old.min, old.max, old.description), old.name
    assert [(u.variable.name, [d.name for d in u.dependencies]) for u in fmi3.outputs] == \
           [(u.variable.name, [d.name for d in u.dependencies]) for u in fmi2.outputs]
    clocked = {v.name for v in ours if v.clocks}
    assert [(u.variable.name, [d.name for d in u.dependencies]) for u in fmi3.initialUnknowns] == \
           [(u.variable.name, [d.name for d in u.dependencies]) for u in fmi2.initialUnknowns
            if u.variable.name not in clocked]


@pytest.mark.parametrize("name", NAMES)
def test_fmpy_simulate_runs_the_fmi3_fmu(fmu3_directory, name: str, tmp_path: Path) -> None:
    out = tmp_path / "out.csv"
    command = [sys.executable, "-m", "fmpy.cli", "simulate", str(fmu3_directory / name), "--stop-time", "1",
               "--output-file", str(out)]
    if name == "SubjugatorHILProxy.fmu":          # the proxy needs its board
        with hil_board() as port:
            done = subprocess.run([*command, "--start-value", "port", str(port)], capture_output=True,
                                  text=True, timeout=120, cwd=tmp_path)
    elif name == "SubjugatorROS2Proxy.fmu":       # and this one its ROS 2 node
        with ros2_node() as domain:
            done = subprocess.run([*command, "--start-values", "domain_id", str(domain), "max_miss_share", "1"],
                                  capture_output=True, text=True, timeout=120, cwd=tmp_path)
    else:
        done = subprocess.run(command, capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert_fmpy_finished(done, out)
    assert len(out.read_text().splitlines()) > 2


def test_the_fmi3_plant_runs_as_the_fmi2_plant_under_fmpy(fmu_directory, fmu3_directory) -> None:
    """The same inputs, the same steps: every output equal to the bit."""
    inputs = np.array([(0.0, 40.0, 40.0, 5.0)], dtype=[("time", float), ("f_xL", float), ("f_xR", float),
                                                       ("f_zF", float)])
    runs = [simulate_fmu(str(folder / "SubjugatorPlant.fmu"), stop_time=5.0, output_interval=0.01,
                         input=inputs, output=["x", "u", "z", "pitch", "count_dvl"])
            for folder in (fmu_directory, fmu3_directory)]
    for column in ("time", "x", "u", "z", "pitch", "count_dvl"):
        assert np.array_equal(runs[0][column], runs[1][column]), column
    assert runs[1]["x"][-1] > 0.5


def test_fmi3_directory_is_beside_the_fmi2_one() -> None:
    assert FMU3_DIRECTORY.parent == FMU_DIRECTORY.parent and FMU3_DIRECTORY != FMU_DIRECTORY

"""The FMI 3.0 forms of our FMUs (build/fmus3/, orchestration/build/fmi3_fmus.py): fmpy
validates each, its description says what the FMI 2.0 one says, `fmpy simulate` runs each,
and one runs as its FMI 2.0 form does, bit for bit, under our master and under fmpy."""
from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from helpers import assert_fmpy_finished, hil_board, ros2_node
from subjugator.engine.fmi3_elements import ELEMENTS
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


def array_elements(fmu: Path) -> dict[str, list[str]]:
    """Each array of an FMI 3.0 FMU that names its elements: the names (fmi3_elements.py)."""
    with zipfile.ZipFile(fmu) as archive:
        root = ET.fromstring(archive.read("modelDescription.xml"))
    return {v.get("name"): e.get("names").split() for v in root.find("ModelVariables")
            for e in v.findall(f"Annotations/Annotation[@type='{ELEMENTS}']/Elements")}


def unknowns(section, array_of: dict[str, str]) -> dict[str, set[str]]:
    """Each unknown's dependencies by name, an array's elements as the array."""
    found: dict[str, set[str]] = {}
    for unknown in section:
        name = array_of.get(unknown.variable.name, unknown.variable.name)
        found.setdefault(name, set()).update(array_of.get(d.name, d.name) for d in unknown.dependencies)
    return found


@pytest.mark.parametrize("name", NAMES)
def test_the_fmi3_description_says_what_the_fmi2_one_says(fmu_directory, fmu3_directory, name: str) -> None:
    """Variable by variable; where the FMI 3.0 form has an array in place of scalars, its
    elements are those scalars, in order, with their types, causality, units and starts;
    an array it adds (the estimators' covariance) is FMI 3.0's only, as a clock is."""
    fmi2 = read_model_description(str(fmu_directory / name))
    fmi3 = read_model_description(str(fmu3_directory / name))
    assert fmi3.guid == fmi2.guid and fmi3.modelName == fmi2.modelName
    assert fmi3.coSimulation.modelIdentifier == fmi2.coSimulation.modelIdentifier
    # fmpy reads FMI 3.0's canGetAndSetFMUState into the attribute of FMI 2.0's spelling
    assert fmi3.coSimulation.canGetAndSetFMUstate == fmi2.coSimulation.canGetAndSetFMUstate
    independent = [v for v in fmi3.modelVariables if v.causality == "independent"]
    assert [v.name for v in independent] == ["time"]
    views = array_elements(fmu3_directory / name)
    array_of = {element: array for array, elements in views.items() for element in elements}
    added = [v.name for v in fmi3.modelVariables if v.dimensions and v.name not in views]
    assert added == (["covariance"] if "EKF" in name else [])
    # a sampling clock is FMI 3.0's only (test_clocked_sensors.py); the outputs it clocks are discrete
    ours = [v for v in fmi3.modelVariables
            if v.causality != "independent" and v.type != "Clock" and v.name not in added]
    assert [v.name for v in ours] == list(dict.fromkeys(array_of.get(v.name, v.name) for v in fmi2.modelVariables))
    by_name = {v.name: v for v in ours}
    for old in fmi2.modelVariables:
        new = by_name[array_of.get(old.name, old.name)]
        if old.name in array_of:
            index = views[new.name].index(old.name)
            start = None if new.start is None else str(new.start).split()[index]
            assert (new.type, new.causality, new.variability, start, new.dimensions[0].start) == \
                   (TYPES[old.type], old.causality, old.variability, old.start, len(views[new.name])), old.name
            assert new.unit in (None, old.unit), old.name
            continue
        assert (new.type, new.valueReference, new.causality, new.variability, new.initial, new.unit,
                new.start, new.min, new.max, new.description) == \
               (TYPES[old.type], old.valueReference, old.causality,
                "discrete" if new.clocks else old.variability, old.initial, old.unit,
                old.start, old.min, old.max, old.description), old.name
    covariance = {"covariance": set().union(*[d for n, d in unknowns(fmi2.outputs, array_of).items()
                                                if n.startswith("P_")])} if added else {}
    assert unknowns(fmi3.outputs, array_of) == {**unknowns(fmi2.outputs, array_of), **covariance}
    clocked = {v.name for v in ours if v.clocks}
    initial = {n: d for n, d in unknowns(fmi2.initialUnknowns, array_of).items() if n not in clocked}
    covariance = {"covariance": set().union(*[d for n, d in initial.items() if n.startswith("P_")])} if added else {}
    assert unknowns(fmi3.initialUnknowns, array_of) == {**initial, **covariance}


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
    """The same thrusts (FMI 2.0: six scalars; FMI 3.0: the array ``thrust``, set through
    the wrapper's array path), the same steps: every output equal to the bit."""
    thrusts = {"f_xL": 40.0, "f_xR": 40.0, "f_yT": 0.0, "f_yB": 0.0, "f_zF": 5.0, "f_zB": 0.0}
    outputs = ["x", "u", "z", "pitch", "count_dvl"]
    runs = [simulate_fmu(str(fmu_directory / "SubjugatorPlant.fmu"), stop_time=5.0, output_interval=0.01,
                         start_values=thrusts, output=outputs),
            simulate_fmu(str(fmu3_directory / "SubjugatorPlant.fmu"), stop_time=5.0, output_interval=0.01,
                         start_values={"thrust": np.array(list(thrusts.values()))}, output=outputs)]
    for column in ("time", *outputs):
        assert np.array_equal(runs[0][column], runs[1][column]), column
    assert runs[1]["x"][-1] > 0.5


def test_fmi3_directory_is_beside_the_fmi2_one() -> None:
    assert FMU3_DIRECTORY.parent == FMU_DIRECTORY.parent and FMU3_DIRECTORY != FMU_DIRECTORY

"""The project's systems as definitions (orchestration/systems): one builder for all,
connectors and parameter types from the FMU classes, and a definition that does not
fit its FMUs refused with a line that names the component.  That the committed
systems/*.ssd are the built ones is tests/external/test_libcosim.py's check."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from subjugator.errors import SystemFileError
from subjugator.ssp import read_ssd
from subjugator.systems import SYSTEMS, Link, Part, SystemDefinition, build_system, write_system_files
from subjugator.systems.definitions import PAPER, PAPER_VEHICLE, REALISTIC_CURRENT, REALISTIC_SYSTEM


def test_every_system_has_its_own_file_and_name() -> None:
    assert len({d.file for d in SYSTEMS}) == len({d.name for d in SYSTEMS}) == len(SYSTEMS) == 14


def test_parameters_are_typed_by_the_fmus_declaration() -> None:
    paper = build_system(PAPER)
    assert paper.component("guidance").parameters["radius"] == ("Real", 6.0)
    vehicle = {name: ("Real", value) for name, value in PAPER_VEHICLE.items()}
    assert paper.component("plant").parameters == {"hydro_scale": ("Real", 1.0), "seed": ("Integer", 0),
                                                   **vehicle}
    assert paper.component("estimator").parameters == paper.component("controller").parameters == vehicle
    realistic = build_system(REALISTIC_SYSTEM)
    plant = realistic.component("plant").parameters
    assert "dvl" not in plant and plant["coriolis"] == ("Integer", 1)    # the DVL is a sensor FMU
    assert plant["current_north"] == ("Real", REALISTIC_CURRENT[0])
    assert realistic.component("dvl").parameters["period"] == ("Real", 0.2)
    assert realistic.component("estimator").parameters["fuse_heave"] == ("Integer", 0)


def test_the_paper_plant_leaves_its_effect_outputs_undeclared() -> None:
    names = {c.name for c in build_system(PAPER).component("plant").connectors}
    assert "x" in names and "count_gyro" not in names and "dvl_u" not in names
    assert "count_gyro" in {c.name for c in build_system(REALISTIC_SYSTEM).component("plant").connectors}


def test_a_new_system_is_one_definition(tmp_path: Path) -> None:
    """The paper's loop with the PD controller: written, read back, the same system."""
    pd = dataclasses.replace(PAPER, file="pd.ssd", name="subjugator_pd",
                             parts=tuple(Part("controller", "SubjugatorPD") if p.name == "controller" else p
                                         for p in PAPER.parts))
    [path] = write_system_files(tmp_path, [pd])
    read = read_ssd(path)
    assert read.name == "subjugator_pd" and read.component("controller").source == "../build/fmus/SubjugatorPD.fmu"
    assert read.connections == build_system(pd).connections and read.stop_time == PAPER.stop_time


@pytest.mark.parametrize("part, message", [
    (Part("plant", "SubjugatorPlant", {"hydro_scael": 1.0}), "component 'plant': FMU SubjugatorPlant has no "
                                                             "parameter 'hydro_scael'"),
    (Part("plant", "SubjugatorPlant", {"seed": 1.5}), "component 'plant': parameter seed=1.5 is not an Integer"),
])
def test_a_binding_the_fmu_lacks_is_refused(part: Part, message: str) -> None:
    with pytest.raises(ValueError) as caught:
        build_system(SystemDefinition("bad.ssd", "bad", (part,), (), 1.0))
    assert str(caught.value) == message


def test_a_link_to_a_connector_the_fmu_lacks_is_refused() -> None:
    wrong = SystemDefinition("bad.ssd", "bad", PAPER.parts, (Link("plant", "estimator", ("dvl_u",)),), 1.0)
    with pytest.raises(SystemFileError, match="component 'plant' declares no connector 'dvl_u'"):
        build_system(wrong)

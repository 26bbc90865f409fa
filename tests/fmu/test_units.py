"""Units are part of the contract: a connector in other units is refused, not misread."""
from __future__ import annotations

import dataclasses
from pathlib import Path

from helpers import subjugator
from subjugator.errors import SystemFileError
from subjugator.ssp import Connector, read_ssd, write_ssd
from subjugator.paths import PAPER_SYSTEM, SYSTEMS_DIRECTORY



def _variant(tmp_path: Path, component: str, connector: str, unit: str) -> Path:
    """systems/paper.ssd with one connector's declared unit changed, FMU sources made absolute."""
    system = read_ssd(PAPER_SYSTEM)
    components = []
    for c in system.components:
        connectors = [dataclasses.replace(k, unit=unit) if (c.name, k.name) == (component, connector)
                      else k for k in c.connectors]
        components.append(dataclasses.replace(c, source=str(system.source_path(c)), connectors=connectors))
    path = tmp_path / "variant.ssd"
    write_ssd(dataclasses.replace(system, components=components), path)
    return path


def test_connection_between_different_units_is_refused_by_the_file_check(tmp_path: Path) -> None:
    path = _variant(tmp_path, "plant", "f_xL", "m")
    try:
        read_ssd(path)
    except SystemFileError as error:
        assert "connection controller.f_xL -> plant.f_xL: unit N does not match m" in str(error)
    else:
        raise AssertionError("a connection from N to m was accepted")


def test_connector_in_other_units_than_its_fmu_is_refused_before_the_run(tmp_path: Path) -> None:
    path = _variant(tmp_path, "plant", "applied_f_xL", "m")     # not connected: only the FMU check sees it
    done = subjugator("run", "--system", str(path), "--stop-time", "0.1", "--no-plots",
                      "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    assert ("component 'plant': connector 'applied_f_xL' is declared in m, the FMU's variable is in N"
            in done.stderr), done.stderr
    assert "Traceback" not in done.stderr


def test_the_committed_systems_agree_with_their_fmus_in_units() -> None:
    for name in ("paper.ssd", "truth_feedback.ssd"):
        system = read_ssd(SYSTEMS_DIRECTORY / name)
        assert all(isinstance(k, Connector) and k.unit for c in system.components for k in c.connectors)

"""The minimal plant contract (orchestration/systems/plant_contract.py): every shipped
system asks of its plant only the six motor forces and the twelve true states (the
paper's own Figure 3 systems also its eq 35 measurements), and the check can fail."""
from __future__ import annotations

import pytest

from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.systems.plant_contract import EQ35_PLANT_SYSTEMS, contract_problems

SHIPPED = sorted(SYSTEMS_DIRECTORY.glob("*.ssd"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.name for p in SHIPPED])
def test_every_shipped_system_passes_the_plant_contract_check(path) -> None:
    assert contract_problems(path) == []


def test_the_sensor_systems_read_no_sensor_of_the_plant() -> None:
    """Only the paper's own systems may read the plant's eq 35 sensors; the sensor systems exist."""
    names = {p.name for p in SHIPPED}
    assert {"adaptive.ssd", "dvl.ssd", "realistic.ssd", "usbl.ssd", "lbl.ssd"} <= names - set(EQ35_PLANT_SYSTEMS)


def test_a_system_reading_the_plants_own_dvl_fails_the_check(tmp_path) -> None:
    """The check is not vacuous: a sensor system rewired to read a plant-internal sensor fails it."""
    text = (SYSTEMS_DIRECTORY / "dvl.ssd").read_text()
    rewired = text.replace('startElement="dvl" startConnector="dvl_u"', 'startElement="plant" startConnector="dvl_u"')
    assert rewired != text
    path = tmp_path / "rewired.ssd"
    path.write_text(rewired)
    assert contract_problems(path) == [
        "rewired.ssd: connects plant.dvl_u, which the minimal plant contract does not provide"]

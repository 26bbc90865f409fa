"""Legal edges of the vehicle parameters: zero drag, added mass and thrust are
physical (an idealised vehicle, a dead motor); zero mass, inertia or size are not."""
from __future__ import annotations

import pytest

from subjugator.fmus.common.vehicle import parameter_table
from subjugator.fmus.controller.pd_fmu import SubjugatorPD
from subjugator.fmus.controller.smc_fmu import SubjugatorSMC
from subjugator.fmus.estimator.ekf_fmu import SubjugatorEKF
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant

ZERO_ALLOWED = ("drag_u", "drag_r", "added_mass_v", "added_mass_q", "thrust_max")


def _initialise(cls, **values: float) -> None:
    slave = cls(instance_name="range-test")
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    for name, value in values.items():
        slave.set_real([refs[name]], [value])
    slave.exit_initialization_mode()


@pytest.mark.parametrize("cls", [SubjugatorPlant, SubjugatorSMC, SubjugatorEKF])
@pytest.mark.parametrize("name", ZERO_ALLOWED)
def test_zero_is_accepted_where_it_is_physical(cls, name: str) -> None:
    _initialise(cls, **{name: 0.0})


def test_the_table_marks_exactly_mass_inertia_and_size_strictly_positive() -> None:
    strict = {r.name for r in parameter_table() if r.strictly_positive}
    assert strict == {"mass", "inertia_x", "inertia_y", "inertia_z", "length", "width"}


@pytest.mark.parametrize("name", ["mass", "inertia_z", "length", "width"])
def test_zero_is_refused_where_it_is_not(name: str) -> None:
    with pytest.raises(Exception):
        _initialise(SubjugatorPlant, **{name: 0.0})


@pytest.mark.parametrize("cls", [SubjugatorSMC, SubjugatorPD])
@pytest.mark.parametrize("mode", [0, 1, 2, 3, 4])
def test_each_allocation_mode_is_accepted(cls, mode: int) -> None:
    slave = cls(instance_name="allocation-test")
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_integer([refs["allocation"]], [mode])
    slave.exit_initialization_mode()
    assert slave.law.allocation == mode


@pytest.mark.parametrize("cls", [SubjugatorSMC, SubjugatorPD])
def test_an_unknown_allocation_mode_is_refused_by_name(cls) -> None:
    slave = cls(instance_name="allocation-test")
    refs = {v.name: v.value_reference for v in slave.vars.values()}
    slave.set_integer([refs["allocation"]], [5])
    with pytest.raises(Exception):
        slave.exit_initialization_mode()
    texts = [m.msg for m in slave.log_queue]
    assert any("controller: parameter allocation = 5" in t and "0 (clip), 1 (scale), 2 (moments_first), 3 (pairs), 4 (qp)" in t
               for t in texts), texts

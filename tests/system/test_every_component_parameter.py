"""``*.variable`` sets a variable in every component that has it: ``*.seed`` changes every
noise of a system whose sensors are their own FMUs, which a study's seed must do."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator import api
from subjugator.engine.manipulators import expand_every_component
from subjugator.engine.units import VariableInfo
from subjugator.errors import ParameterError
from subjugator.studies.grid import SEED_KEY


def _variables(**components: tuple[str, ...]) -> dict:
    return {c: {n: VariableInfo(n, "parameter", "Integer") for n in names} for c, names in components.items()}


def test_a_star_name_expands_to_every_holder_in_order():
    variables = _variables(plant=("seed", "mass"), gyro=("seed",), estimator=("preset",))
    expanded = expand_every_component(variables, {"plant.mass": 70, "*.seed": 4})
    assert expanded == [("plant.mass", 70), ("plant.seed", 4), ("gyro.seed", 4)]


def test_a_star_name_no_component_has_is_refused_with_the_closest():
    variables = _variables(plant=("seed",), gyro=("seed",))
    with pytest.raises(ParameterError, match=r"parameter \*\.sed: no component has a settable 'sed'; closest: seed"):
        expand_every_component(variables, {"*.sed": 1})


def test_the_study_seed_changes_every_sensor_noise():
    """On realistic.ssd two seeds give different gyro and depth noise, as a study's seeds must."""
    runs = [api.simulate("realistic", parameters={SEED_KEY: seed}, stop_time=2.0) for seed in (0, 1)]
    assert all(r.ok for r in runs)
    for signal in ("gyro.p_meas", "depth.z_meas", "compass.yaw_meas"):
        noise = [r[signal] - r[f"plant.{signal.split('.')[1].removesuffix('_meas')}"] for r in runs]
        assert not np.allclose(noise[0], noise[1]), signal

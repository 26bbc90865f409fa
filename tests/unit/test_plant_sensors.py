"""The plant's sensors (paper III.C, eq 35): what is measured, and how noisy."""
from __future__ import annotations

import numpy as np

from subjugator.fmus.common.kinematics import wrap_angle
from subjugator.fmus.common.measurement import MEASURED_STATES, NOISE_STD
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant


def _plant(**values: float) -> SubjugatorPlant:
    plant = SubjugatorPlant(instance_name="sensor-test")
    names = {v.name: v.value_reference for v in plant.vars.values()}
    for name, value in values.items():
        if name == "seed":
            plant.seed = int(value)
        else:
            plant.set_real([names[name]], [value])
    plant.exit_initialization_mode()
    return plant


def _measure(plant: SubjugatorPlant, steps: int) -> np.ndarray:
    rows = []
    for k in range(steps):
        assert plant.do_step(k * 0.01, 0.01)
        rows.append(plant.measurement_output.get())
    return np.array(rows)


def test_x_y_velocities_and_positions_are_not_measured() -> None:
    assert set(MEASURED_STATES) == {"w", "p", "q", "r", "z", "roll", "pitch", "yaw"}


def test_zero_noise_gives_exact_measurements() -> None:
    plant = _plant(**{f"noise_std_{n}": 0.0 for n in MEASURED_STATES},
                   initial_z=2.0, initial_yaw=0.3, initial_w=0.1, f_zF=-20.0)
    measured = _measure(plant, 50)
    truth = plant.state_output.as_dict()
    # the measured angles are wrapped (eq 35's residuals wrap); (a + pi) mod 2 pi - pi may
    # move an angle the state keeps unwrapped (pitch) by a rounding
    expected = [wrap_angle(truth[n]) if n in ("roll", "pitch", "yaw") else truth[n] for n in MEASURED_STATES]
    assert np.array_equal(measured[-1], expected)


def test_noise_has_the_configured_spread() -> None:
    plant = _plant(initial_z=2.0)
    errors = _measure(plant, 4000) - np.array([0, 0, 0, 0, 2.0, 0, 0, 0])
    expected = np.array([NOISE_STD[n] for n in MEASURED_STATES])
    assert np.allclose(errors.std(axis=0), expected, rtol=0.06)
    assert np.allclose(errors.mean(axis=0), 0.0, atol=4 * expected / np.sqrt(4000))


def test_seed_makes_the_noise_repeatable_and_distinct() -> None:
    first, again, other = (_measure(_plant(seed=s), 20) for s in (7, 7, 8))
    assert np.array_equal(first, again)
    assert not np.array_equal(first, other)

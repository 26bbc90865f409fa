"""Every vehicle the toolkit ships can exist, but the paper's as printed, which is flagged.

The conditions (fmus/common/vehicle_constraints.py): inertia positive, the triangle
inequality of the principal moments, each radius of gyration inside the hull's bound.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from subjugator.fmus.common import vehicle
from subjugator.fmus.common.vehicle import (INCH, NOMINAL, PAPER_PRINTED, parameter_table, parameter_values,
                                 parameters_from_values)
from subjugator.fmus.common.vehicle_constraints import PARAMETER_SETS, hull_gyration_bounds, physical_violations
from subjugator.ssp import read_ssd

SYSTEMS = Path(__file__).resolve().parents[2] / "systems"
#: Components that carry the vehicle model (plant: the truth; controller, estimator: nominal).
MODEL_CARRIERS = ("plant", "controller", "estimator")


def test_the_hull_bounds_are_the_corner_distances_of_the_papers_box() -> None:
    """53.37 x 29.1 x 27.45 in (IV.A): 20.0, 30.0 and 30.4 in from the x, y and z axes."""
    bounds = np.array(hull_gyration_bounds()) / INCH
    np.testing.assert_allclose(bounds, [20.002, 30.008, 30.394], atol=1e-3)


def test_the_printed_radii_break_the_hull_bound_about_x_only() -> None:
    problems = physical_violations(PAPER_PRINTED)
    assert len(problems) == 1 and "about x" in problems[0], problems
    assert PAPER_PRINTED.inertia == tuple(vehicle.MASS * (np.array([24.6402, 9.7861, 23.9856]) * INCH) ** 2)


def test_the_physical_vehicle_is_the_printed_one_with_x_and_y_exchanged() -> None:
    assert physical_violations(NOMINAL) == []
    assert NOMINAL.inertia == (PAPER_PRINTED.inertia[1], PAPER_PRINTED.inertia[0], PAPER_PRINTED.inertia[2])
    assert NOMINAL.inertia[0] < NOMINAL.inertia[2] < NOMINAL.inertia[1]     # long in x: I_x smallest


@pytest.mark.parametrize("name", sorted(PARAMETER_SETS))
def test_every_shipped_parameter_set_is_physical_or_flagged(name: str) -> None:
    entry = PARAMETER_SETS[name]
    assert (physical_violations(entry.parameters) == []) is entry.physical, name
    assert entry.use


@pytest.mark.parametrize("moments, broken", [
    ((1.0, 1.0, 3.0), "triangle inequality"), ((0.0, 1.0, 1.0), "not positive"),
    ((-1.0, 1.0, 1.0), "not positive")])
def test_each_condition_is_checked(moments: tuple, broken: str) -> None:
    problems = physical_violations(dataclasses.replace(NOMINAL, inertia=moments))
    assert any(broken in p for p in problems), problems


def test_a_radius_just_inside_the_bound_passes_and_just_outside_fails() -> None:
    bound = hull_gyration_bounds()[0]
    for factor, ok in ((0.999, True), (1.001, False)):
        ix = NOMINAL.mass * (factor * bound) ** 2
        params = dataclasses.replace(NOMINAL, inertia=(ix, *NOMINAL.inertia[1:]))
        assert (physical_violations(params) == []) is ok


def system_vehicles() -> list[tuple[str, str, dict]]:
    """(file, component, vehicle values) of every model-carrying component of every shipped
    system: the FMU's defaults with the file's bindings over them."""
    defaults = {row.name: row.value for row in parameter_table()}
    found = []
    for path in sorted(SYSTEMS.glob("*.ssd")):
        for component in read_ssd(path).components:
            if component.name in MODEL_CARRIERS:
                bound = {n: float(v) for n, (_, v) in component.parameters.items() if n in defaults}
                found.append((path.name, component.name, {**defaults, **bound}))
    return found


def test_every_shipped_system_has_the_physical_vehicle_but_the_paper_which_has_the_printed() -> None:
    vehicles = system_vehicles()
    assert {file for file, _, _ in vehicles} >= {"paper.ssd", "realistic.ssd", "truth_feedback.ssd"}
    for file, component, values in vehicles:
        params = parameters_from_values(values)
        if file == "paper.ssd":
            assert values == parameter_values(PAPER_PRINTED), (file, component)
            assert physical_violations(params), "the printed vehicle must be flagged, not accepted"
            assert not PARAMETER_SETS["paper_printed"].physical
        else:
            assert values == parameter_values(NOMINAL), (file, component)
            assert physical_violations(params) == [], (file, component)


def test_the_printed_radius_about_x_exceeds_its_bound_by_a_quarter() -> None:
    k_x = math.sqrt(PAPER_PRINTED.inertia[0] / PAPER_PRINTED.mass) / INCH
    assert k_x == pytest.approx(24.6402) and k_x / (hull_gyration_bounds()[0] / INCH) > 1.23

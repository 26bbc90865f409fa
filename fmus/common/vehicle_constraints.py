"""Whether a vehicle parameter set can exist: the rigid body's inertia against its hull.

Three conditions of a rigid body's principal moments of inertia I_x, I_y, I_z about its
centre of mass (the body axes of eq 10 are principal: M_RB is diagonal):

* positive definite: I_i > 0 (I_x = sum m (y^2 + z^2) and its kin, zero only for
  mass on a line);
* the triangle inequality, I_x + I_y >= I_z and its two permutations: from the same
  sums, I_x + I_y - I_z = 2 sum m z^2 >= 0;
* each radius of gyration k_i = sqrt(I_i / m) at most the largest distance of the
  hull from axis i: k_i^2 is the mass-weighted mean of the squared distance, so it
  cannot exceed the largest one.  For the L x W x H box of paper IV.A that distance is
  the corner's: sqrt(W^2 + H^2) / 2 about x, sqrt(L^2 + H^2) / 2 about y,
  sqrt(L^2 + W^2) / 2 about z (20.0, 30.0, 30.4 in).

:data:`PARAMETER_SETS` names every vehicle parameter set the toolkit ships, each flagged
physical or not; the paper's printed set is the one that is not, kept only to reproduce
the paper (tests/unit/test_vehicle_constraints.py checks both, and the systems).
"""
from __future__ import annotations

import math
from typing import NamedTuple

from .vehicle import HEIGHT, LENGTH, NOMINAL, PAPER_PRINTED, WIDTH, VehicleParameters

AXES = "xyz"


def hull_gyration_bounds(length: float = LENGTH, width: float = WIDTH,
                         height: float = HEIGHT) -> tuple[float, float, float]:
    """The largest radius of gyration about body x, y, z (m) of any mass inside an
    L x W x H box centred on the origin: the distance of its corner from each axis."""
    return (math.hypot(width, height) / 2.0, math.hypot(length, height) / 2.0,
            math.hypot(length, width) / 2.0)


def physical_violations(params: VehicleParameters, height: float = HEIGHT) -> list[str]:
    """Every condition of the module docstring that ``params`` breaks, one sentence each
    (empty: the rigid body can exist).  The hull is the box of ``params``' length and
    width and of ``height`` (the vehicle parameters carry no height: eq 14 needs none)."""
    inertia = params.inertia
    problems = [f"inertia_{a} = {i!r} kg.m2 is not positive" for a, i in zip(AXES, inertia) if not i > 0.0]
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        if inertia[i] + inertia[j] < inertia[k]:
            problems.append(f"inertia_{AXES[k]} = {inertia[k]:.6g} kg.m2 exceeds inertia_{AXES[i]} + "
                            f"inertia_{AXES[j]} = {inertia[i] + inertia[j]:.6g} kg.m2 (triangle inequality)")
    bounds = hull_gyration_bounds(params.length, params.width, height)
    for axis, moment, bound in zip(AXES, inertia, bounds):
        if moment > 0.0 and params.mass > 0.0 and math.sqrt(moment / params.mass) > bound:
            problems.append(f"radius of gyration about {axis} {math.sqrt(moment / params.mass):.4f} m "
                            f"exceeds the hull's {bound:.4f} m (corner distance from the {axis} axis)")
    return problems


class ParameterSet(NamedTuple):
    """One vehicle parameter set the toolkit ships."""

    parameters: VehicleParameters
    physical: bool
    use: str


#: Every vehicle parameter set the toolkit ships, by name.
PARAMETER_SETS: dict[str, ParameterSet] = {
    "physical": ParameterSet(NOMINAL, True, "the FMUs' default and every system but paper.ssd"),
    "paper_printed": ParameterSet(PAPER_PRINTED, False,
                                  "paper.ssd only: the radii as printed in paper IV.A, to reproduce "
                                  "its run to the bit (radius about x above the hull's bound)"),
}

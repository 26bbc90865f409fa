"""The observability analysis (orchestration/studies/observability.py) gives the known
results: without absolute aiding north and east are unobservable, with a DVL as without;
one position-aiding sensor makes every analysed state observable."""
from __future__ import annotations

import numpy as np

from subjugator.studies.observability import observability


def _null_span(result, state: str) -> float:
    """How much of the unit direction of ``state`` lies in the unobservable subspace (0-1)."""
    names = result.states
    basis = np.array([[d.get(n, 0.0) for n in names] for d in result.unobservable])
    if not len(basis):
        return 0.0
    q, _ = np.linalg.qr(basis.T)
    e = np.zeros(len(names))
    e[names.index(state)] = 1.0
    return float(np.linalg.norm(q.T @ e))


def test_without_absolute_aiding_north_and_east_are_unobservable() -> None:
    for sensors in (("imu", "compass", "depth"), ("imu", "compass", "depth", "dvl")):
        result = observability("no aiding", sensors, False, duration=20.0)
        assert result.rank < len(result.states)
        # north and east lie in the unobservable subspace (up to the 3-decimal rounding of the directions)
        assert _null_span(result, "x") > 0.95 and _null_span(result, "y") > 0.95, result.unobservable
        assert _null_span(result, "z") < 0.05                 # depth is measured


def test_a_usbl_makes_every_state_observable() -> None:
    result = observability("usbl", ("imu", "compass", "depth", "usbl"), False, duration=20.0)
    assert result.rank == len(result.states) and result.unobservable == ()

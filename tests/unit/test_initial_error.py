"""The evaluation's initial estimation error: a draw from the estimator's own P0, the same
draw for both estimators of a seed (paired), different across seeds."""
from __future__ import annotations

import numpy as np

from subjugator.fmus.common.vehicle import STATE_NAMES
from subjugator.paths import SYSTEMS_DIRECTORY
from subjugator.studies.initial_error import estimator_initial, initial_error, initial_error_parameters


def test_the_draw_has_the_stated_spread_and_differs_by_seed() -> None:
    std = np.array([0.01] * 6 + [0.1] * 3 + [0.02] * 3)
    draws = np.array([initial_error(seed, std) for seed in range(4000)])
    assert np.allclose(draws.std(axis=0) / std, 1.0, atol=0.05)
    assert np.allclose(draws.mean(axis=0) / std, 0.0, atol=0.05)
    assert not np.array_equal(draws[0], draws[1])


def test_both_estimators_start_with_the_same_error_of_their_p0() -> None:
    adaptive = SYSTEMS_DIRECTORY / "realistic.ssd"
    paper = SYSTEMS_DIRECTORY / "paper.ssd"
    std, has_offsets = estimator_initial(adaptive)
    assert has_offsets and not estimator_initial(paper)[1]
    offsets = initial_error_parameters(adaptive, 3, {})
    starts = initial_error_parameters(paper, 3, {"x": 2.0})
    error_adaptive = np.array([offsets[f"estimator.initial_offset_{n}"] for n in STATE_NAMES])
    error_paper = np.array([starts[f"estimator.initial_{n}"] for n in STATE_NAMES]) - np.eye(12)[6] * 2.0
    np.testing.assert_allclose(error_adaptive, error_paper, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(error_adaptive, initial_error(3, std))

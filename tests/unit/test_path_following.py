"""The path-following study's cross-track error (orchestration/studies/path_following.py):
the distance from the lane being flown, on the lanes' straight parts only."""
from __future__ import annotations

import numpy as np

from subjugator.studies.path_following import END_MARGIN, LINE, SCENARIOS, cross_track, lanes


def test_the_survey_has_its_four_lanes_and_the_line_one() -> None:
    survey = lanes(SCENARIOS["survey"][0])
    assert len(survey) == 4 and all(np.linalg.norm(b - a) == 8.0 for a, b in survey)
    assert [tuple(a[1] for a in lane) for lane in survey] == [(0.0, 0.0), (2.0, 2.0), (4.0, 4.0), (6.0, 6.0)]
    assert len(lanes(LINE)) == 1


def test_the_error_is_the_distance_off_the_lane_and_nothing_in_the_turns() -> None:
    survey = SCENARIOS["survey"][0]
    x = np.array([4.0, 4.0, 4.0, 8.5, 0.5 * END_MARGIN, 4.0])
    y = np.array([0.1, -0.15, 2.05, 1.0, 0.0, 1.0])
    error = cross_track(survey, x, y)
    np.testing.assert_allclose(error[:3], [0.1, 0.15, 0.05])
    assert np.all(np.isnan(error[3:]))          # beyond a lane's end, near its end, between two lanes

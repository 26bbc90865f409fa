"""The SMC's uncertainty bound of eq 31 sized for the paper's scales 0.5-2 (bound 1, the
default) beside 0-4 (bound 3), at the robustness study's hydrodynamic scales, 300 s,
with true-state feedback and with the EKF in the loop (``make sweep-bound``).
See results/robustness/README.md.
"""
from __future__ import annotations

from ..grid_study import GridPart, GridStudy
from .robustness import SCALES

GRID = (SCALES, "controller.uncertainty_bound=1,3")

STUDY = GridStudy(
    name="uncertainty-bound",
    summary="the SMC's uncertainty bound (eq 31) sized for scales 0.5-2 beside 0-4, at scales 0.5-4, 300 s, "
            "truth feedback and EKF in the loop",
    out="results/robustness/uncertainty_bound",
    parts=(GridPart("truth_feedback", "truth_feedback.ssd", GRID, stop_time=300.0),
           GridPart("ekf_in_loop", "paper.ssd", GRID, stop_time=300.0)))

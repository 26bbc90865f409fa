"""The robustness study (``make sweep``): the paper's hydrodynamic scales 0.5-4 (true
added mass and damping over the controller's nominal model), SMC against PD, 300 s,
with the EKF in the loop (Figure 3, systems/paper.ssd) and with true-state feedback
(systems/truth_feedback.ssd) on the Gauss-Seidel and the Jacobi master: Figures 8-9.
See results/robustness/README.md.
"""
from __future__ import annotations

from ..grid_study import GridPart, GridStudy

#: The paper's hydrodynamic scales (Figure 9's and beyond).
SCALES = "plant.hydro_scale=0.5,0.6,0.75,1,1.5,2,3,4"
GRID = (SCALES, "controller=smc,pd")

STUDY = GridStudy(
    name="robustness",
    summary="the paper's hydrodynamic scales 0.5-4, SMC and PD, 300 s, EKF in the loop and truth feedback "
            "(Gauss-Seidel, Jacobi): Figures 8-9",
    out="results/robustness",
    parts=(GridPart("ekf_in_loop", "paper.ssd", GRID, stop_time=300.0),
           GridPart("truth_feedback", "truth_feedback.ssd", GRID, stop_time=300.0),
           GridPart("truth_feedback_jacobi", "truth_feedback.ssd", GRID, stop_time=300.0, algorithm="jacobi")))

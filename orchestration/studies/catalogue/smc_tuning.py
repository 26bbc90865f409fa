"""How the previous revision's SMC gains were chosen with the scale allocation
(``make tune-smc``): the allocation, the approach speed and the rotational reaching
gains, with truth feedback on the Jacobi master and with the EKF in the loop, then
the boundary layers at the chosen gains; the system's 300 s, no figures.
See results/robustness/README.md (smc_tuning_saturation/).
"""
from __future__ import annotations

from ..grid_study import GridPart, GridStudy

PHI = tuple((f"controller.phi_{d}", "0.2") for d in "uvwpqr")
FIXED = (tuple(pair for d in "uvw" for pair in ((f"controller.lambda_{d}", "3"), (f"controller.eta_{d}", "150")))
         + tuple((f"controller.lambda_{d}", "2") for d in "pqr")
         + (("controller.uncertainty_bound", "1"), ("controller.approach_rate", "0")))
GRID = ("controller.allocation=0,1,2", "controller.approach_speed=0,2",
        "controller.eta_p+controller.eta_q+controller.eta_r=20,30,35")
LAYER = ("controller.phi_u+controller.phi_v+controller.phi_w=0.02,0.05,0.1,0.2",
         "controller.phi_p+controller.phi_q+controller.phi_r=0.1,0.2")
LAYER_FIXED = (("controller.allocation", "1"), ("controller.approach_speed", "2"),
               *((f"controller.eta_{d}", "35") for d in "pqr"))

STUDY = GridStudy(
    name="smc-tuning",
    summary="how the previous SMC gains were chosen (scale allocation): reaching gains, then boundary layers, "
            "truth feedback (Jacobi) and EKF in the loop",
    out="results/robustness/smc_tuning_saturation",
    parts=(GridPart("truth_jacobi", "truth_feedback.ssd", GRID, PHI + FIXED, algorithm="jacobi", plots=False),
           GridPart("ekf_in_loop", "paper.ssd", GRID, PHI + FIXED, plots=False),
           GridPart("boundary_layer", "paper.ssd", LAYER, LAYER_FIXED + FIXED, plots=False)))

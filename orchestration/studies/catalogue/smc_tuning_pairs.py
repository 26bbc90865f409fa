"""The re-tuning of the SMC's gains for the pairs allocation, the defaults of
fmus/controller/sliding_mode.py (``make tune-smc-pairs``): truth feedback on the Jacobi
master, 20 s (ITAE is the approach: the error is 1e-14 m after it), then the chosen
gains with the EKF in the loop, 300 s, with the scale and the pairs allocation; no
figures.  See results/robustness/README.md (smc_tuning_saturation/pairs_*).
"""
from __future__ import annotations

from ..grid_study import GridPart, GridStudy

FIXED = (tuple((f"controller.lambda_{d}", "3") for d in "uvw")
         + tuple((f"controller.phi_{d}", "0.2") for d in "uvwpqr")
         + (("controller.uncertainty_bound", "1"), ("controller.approach_rate", "0")))
GRID = ("controller.allocation=1,3", "controller.approach_speed=2,4",
        "controller.eta_u+controller.eta_v+controller.eta_w=150,180",
        "controller.eta_p+controller.eta_q+controller.eta_r=35,50",
        "controller.lambda_p+controller.lambda_q+controller.lambda_r=3,4")

STUDY = GridStudy(
    name="smc-tuning-pairs",
    summary="the SMC's gains for the pairs allocation (sliding_mode.py's defaults): truth feedback (Jacobi) 20 s, "
            "then EKF in the loop 300 s",
    out="results/robustness/smc_tuning_saturation",
    parts=(GridPart("pairs_truth_jacobi", "truth_feedback.ssd", GRID, FIXED, stop_time=20.0, algorithm="jacobi",
                    plots=False),
           GridPart("pairs_ekf_in_loop", "paper.ssd", ("controller.allocation=1,3",), stop_time=300.0,
                    plots=False)))

"""The sweep that benchmarks/sweep_scaling.py times on 1 and on 2 workers: four 300 s
paper runs (the scales of Figure 9 and 2), long enough that a run process's start-up
is a small part of each; no figures.
"""
from __future__ import annotations

from ..grid_study import GridPart, GridStudy

STUDY = GridStudy(
    name="bench-scaling",
    summary="benchmarks/sweep_scaling.py's sweep: four 300 s paper runs (SMC at scales 0.6, 1, 2, 4), no figures",
    out="out/bench-scaling",
    parts=(GridPart(".", "paper.ssd", ("plant.hydro_scale=0.6,1,2,4", "controller=smc"), stop_time=300.0,
                    plots=False),))

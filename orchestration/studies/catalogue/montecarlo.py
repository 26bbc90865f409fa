"""The Monte Carlo study (``make montecarlo``): 4 hydrodynamic scales x SMC and PD x 125
noise seeds = 1,000 runs of 30 s (the approach and the first part of lap 1), with the
mean, the spread and the 95 % Student-t interval of every metric per point.
See results/montecarlo/README.md.
"""
from __future__ import annotations

from ..grid_study import GridPart, GridStudy

STUDY = GridStudy(
    name="montecarlo",
    summary="4 hydrodynamic scales x SMC and PD x 125 noise seeds, 30 s: mean, spread and 95 % intervals",
    out="results/montecarlo",
    parts=(GridPart(".", "paper.ssd", ("plant.hydro_scale=0.5,1,2,4", "controller=smc,pd"), seeds=125,
                    stop_time=30.0),))

"""The sweep whose throughput ``make bench`` measures (benchmarks/scale.py): the paper's
system, its 300 s, at 12 hydrodynamic scales; ``--seeds N`` makes it 12 N runs.  Its
tables only show that every executor gives the same bytes; no figures.
"""
from __future__ import annotations

from ..grid_study import GridPart, GridStudy

SCALES = ("0.5", "0.6", "0.75", "0.8", "1", "1.25", "1.5", "2", "2.5", "3", "3.5", "4")

STUDY = GridStudy(
    name="bench-throughput",
    summary="make bench's sweep: 300 s paper runs at 12 hydrodynamic scales (--seeds N: 12 N runs), no figures",
    out="out/bench-throughput",
    parts=(GridPart(".", "paper.ssd", (f"plant.hydro_scale={','.join(SCALES)}",), plots=False),))

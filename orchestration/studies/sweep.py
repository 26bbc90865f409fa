"""A sweep: run a grid of parameter values over a system, in parallel (a study of
one case, carried out as every study is: ``subjugator study --list`` names the
project's).

Runs execute in reusable run processes (``--workers N`` of them, each running
one run after another in its own interpreter; a run that crashes its process
is a failed row and a fresh process takes over), or on a Dask distributed
cluster (``--scheduler ADDRESS``), which needs no filesystem shared with this
machine: the system's FMUs travel to each worker once, each run's metrics and
path come back here (docs/clusters.md).  Every name and value is checked
against the system's FMUs before anything is launched.

Grid keys:

* ``component.variable=v1,v2,...``: a parameter, as ``subjugator run --set``;
* ``a.x+b.y=v1,v2``: several parameters that take the same value together
  (e.g. the three linear PD gains);
* ``component=alias,...``: the FMU of a component, as ``--replace``; the
  aliases are the catalogue's (``smc``, ``pd``, ...), anything else is a path.

Results in DIR: table.csv and table.md, one row per run in grid order (the
first ``--grid`` varies slowest, seeds fastest), with its parameters, status,
reason if failed or if the vehicle lost the path (status "tracking_lost", as
``subjugator run`` says it: a complete run, whose metrics count in the summary), and
metrics.  They hold no wall times and no paths, so the
same grid gives the same table bit for bit whichever executor and worker count
ran it; wall times go to timing.csv.  With ``--seeds N`` every grid point runs
over *.seed = 0..N-1 (every component's seed) and summary.csv/.md give, per metric over the
complete runs, the mean, the sample standard deviation (ddof 1) and the 95 %
Student-t confidence interval of the mean, and how many runs failed or lost the path.  ``runs/<id>/`` holds each run's
metrics.json, path.csv and stderr.txt; ``--resume`` reruns only the runs whose
folder holds no complete result.  The exit status is 0 when every run
completed (a lost path is a finding of the study, not a failure of it), 1 when any
failed, 130 when interrupted (the table is written in
every case: an unfinished run is a row with status "interrupted").
"""
from __future__ import annotations

from pathlib import Path

from .grid_study import GridPart, GridStudy


def sweep_study(grid: list[str], *, system: Path, seeds: int | None = None, stop_time: float | None = None,
                step: float | None = None, fixed: tuple[tuple[str, str], ...] = (),
                keep: tuple[dict[str, str], ...] = (), algorithm: str | None = None,
                tracking_bound: float | None = None, plots: bool = True) -> GridStudy:
    """The study of ``subjugator sweep``: one grid over ``system``, its tables in the
    output folder itself."""
    part = GridPart(".", str(system), tuple(grid), fixed, seeds, stop_time, step, algorithm, tracking_bound,
                    keep, plots)
    return GridStudy("sweep", "a grid given on the command line", ".", (part,))

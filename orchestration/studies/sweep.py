"""A sweep: run a grid of parameter values over a system, in parallel.

Each run is its own process (``subjugator run ... --no-plots``)
because pythonfmu FMUs do not unload cleanly within one; the sweep itself only
starts processes, waits for them and collects their metrics.  Runs execute on
local worker threads (``--workers N``, each waiting on one child process) or on
a Dask distributed cluster (``--scheduler ADDRESS``; the workers must see this
repository and the output directory at the same paths).

Grid keys:

* ``component.variable=v1,v2,...``: a parameter, passed on as ``--set``;
* ``a.x+b.y=v1,v2``: several parameters that take the same value together
  (e.g. the three linear PD gains);
* ``component=alias,...``: the FMU of a component, passed on as ``--replace``;
  the aliases are CONTROLLER_ALIASES (``smc``, ``pd``), anything else is a path.

Results in DIR: table.csv and table.md, one row per run in grid order (the
first ``--grid`` varies slowest, seeds fastest), with its parameters, status,
reason if failed, and metrics.  They hold no wall times and no paths, so the
same grid gives the same table bit for bit whichever executor and worker count
ran it; wall times go to timing.csv.  With ``--seeds N`` every grid point runs
over plant.seed = 0..N-1 and summary.csv/.md give the mean and the sample
standard deviation (ddof = 1) of every metric over its successful runs.
"""
from __future__ import annotations

import os
import time as clock
from pathlib import Path

from orchestration.errors import ConfigurationError

from .executors import Progress, run_dask, run_local
from .grid import GridAxis, plan
from .tables import write_results


def run_sweep(axes: list[GridAxis], *, system: Path, out: Path, fmu_dir: Path, seeds: int | None = None,
              stop_time: float | None = None, step: float | None = None, fixed: tuple[str, ...] = (),
              keep: tuple[dict[str, str], ...] = (), algorithm: str | None = None,
              workers: int | None = None, scheduler: str | None = None, plots: bool = True,
              command: str = "") -> dict:
    """Plan, run (locally or on ``scheduler``), write the tables (and figures); returns
    the sweep's record (sweep.json)."""
    if seeds is not None and seeds < 1:
        raise ConfigurationError(f"seeds {seeds}: must be at least 1")
    if workers is not None and workers < 1:
        raise ConfigurationError(f"workers {workers}: must be at least 1")
    workers = workers or os.cpu_count() or 1
    if not system.is_file():
        raise ConfigurationError(f"system {system}: no such file")
    specs = plan(axes, seeds, system=system, out=out, fmu_dir=fmu_dir, stop_time=stop_time, step=step,
                 fixed=list(fixed), keep=list(keep), algorithm=algorithm)
    out.mkdir(parents=True, exist_ok=True)
    progress = Progress(len(specs))
    outcomes = run_dask(specs, scheduler, progress) if scheduler else run_local(specs, workers, progress)
    failed = sum(o.status != "ok" for o in outcomes)
    about = {"command": command, "executor": f"dask {scheduler}" if scheduler else "local",
             "workers": None if scheduler else workers, "runs": len(specs), "failed": failed,
             "wall_time_s": clock.perf_counter() - progress.start}
    write_results(out, specs, outcomes, seeds is not None, about)
    if plots and any("plant.hydro_scale" in a.names for a in axes):
        from .figures import write_sweep_figures
        write_sweep_figures(out, command)
    return about

"""A sweep: run a grid of parameter values over a system, in parallel.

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
over plant.seed = 0..N-1 and summary.csv/.md give, per metric over the
complete runs, the mean, the sample standard deviation (ddof 1) and the 95 %
Student-t confidence interval of the mean, and how many runs failed or lost the path.  ``runs/<id>/`` holds each run's
metrics.json, path.csv and stderr.txt; ``--resume`` reruns only the runs whose
folder holds no complete result.  The exit status is 0 when every run
completed (a lost path is a finding of the study, not a failure of it), 1 when any
failed, 130 when interrupted (the table is written in
every case: an unfinished run is a row with status "interrupted").
"""
from __future__ import annotations

import os
import time as clock
from pathlib import Path

from orchestration.errors import ConfigurationError
from orchestration.reports.metrics import checked_tracking_bound
from orchestration.ssp.package import open_system

from .bundle import Bundle, collect, content_key
from .executors import Job, Progress, run_dask, run_local
from .grid import Experiment, GridAxis, RunSpec, plan
from .preflight import check_runs
from .records import completed, run_folder, write_run
from .runner import COMPLETE, RunReport
from .tables import write_results


def _jobs(specs: list[RunSpec], bundle: Bundle, experiment: Experiment, out: Path, local: bool) -> list[Job]:
    jobs = []
    for spec in specs:
        where = (lambda key: bundle.files[key]) if local else Path
        made = bundle.task(spec, experiment, spec.command(experiment, run_folder(out, spec)), where)
        jobs.append(Job(spec, None, {}, made) if isinstance(made, str) else Job(spec, *made))
    return jobs


def _fingerprints(jobs: list[Job], experiment: Experiment, system: str) -> dict[int, str]:
    """Each run's fingerprint: its settings, the experiment, the system file's and its FMUs' contents."""
    return {job.spec.index: job.spec.fingerprint(experiment, (system, *sorted(set(job.identities.values()))))
            for job in jobs}


def _carry_out(jobs: list[Job], specs: list[RunSpec], reports: dict[int, RunReport], out: Path,
               fingerprints: dict[int, str], bundle: Bundle, scheduler: str | None, workers: int,
               runs_per_process: int | None, bar: Progress) -> bool:
    """Run ``jobs``, each report's folder written and kept in ``reports`` as it comes;
    returns whether Ctrl-C ended it."""
    def done(report: RunReport) -> None:
        spec = specs[report.index]
        if report.status != "interrupted":
            write_run(out, spec, report, fingerprints[spec.index])
            reports[report.index] = report
        bar.update(report)

    try:
        if scheduler:
            run_dask(jobs, scheduler, bundle, done)
        else:
            run_local(jobs, workers, done, runs_per_process)
    except KeyboardInterrupt:
        return True
    finally:
        bar.close()
    return False


def run_sweep(axes: list[GridAxis], *, system: Path, out: Path, fmu_dir: Path, seeds: int | None = None,
              stop_time: float | None = None, step: float | None = None, fixed: tuple[tuple[str, str], ...] = (),
              keep: tuple[dict[str, str], ...] = (), algorithm: str | None = None,
              workers: int | None = None, scheduler: str | None = None, plots: bool = True,
              resume: bool = False, progress: bool | None = None, runs_per_process: int | None = None,
              command: str = "", tracking_bound: float | None = None) -> dict:
    """Check, plan, run (locally or on ``scheduler``), write the tables (and figures);
    returns the sweep's record (sweep.json), with "interrupted" True after Ctrl-C."""
    if seeds is not None and seeds < 1:
        raise ConfigurationError(f"seeds {seeds}: must be at least 1")
    if workers is not None and workers < 1:
        raise ConfigurationError(f"workers {workers}: must be at least 1")
    if tracking_bound is not None:
        checked_tracking_bound(tracking_bound)
    workers = workers or os.cpu_count() or 1
    if not system.is_file():
        raise ConfigurationError(f"system {system}: no such file")
    specs = plan(axes, seeds, fmu_dir=fmu_dir, fixed=list(fixed), keep=list(keep))
    experiment = Experiment(str(system), stop_time, step, algorithm, tracking_bound)
    start = clock.perf_counter()
    with open_system(system) as structure:
        check_runs(structure, specs, experiment)
        bundle = collect(structure, specs)
        jobs = _jobs(specs, bundle, experiment, out, local=scheduler is None)
        fingerprints = _fingerprints(jobs, experiment, content_key(system))
        out.mkdir(parents=True, exist_ok=True)
        reports: dict[int, RunReport] = completed(out, specs, fingerprints) if resume else {}
        jobs = [job for job in jobs if job.spec.index not in reports]
        interrupted = _carry_out(jobs, specs, reports, out, fingerprints, bundle, scheduler, workers,
                                 runs_per_process, Progress(len(specs), progress, initial=len(reports)))
    failed = sum(r.status not in COMPLETE for r in reports.values())
    about = {"command": command, "executor": f"dask {scheduler}" if scheduler else "local",
             "workers": None if scheduler else workers, "runs": len(specs), "failed": failed,
             "tracking_lost": sum(r.status == "tracking_lost" for r in reports.values()),
             "resumed": len(specs) - len(jobs), "not_run": len(specs) - len(reports),
             "interrupted": interrupted, "wall_time_s": clock.perf_counter() - start}
    if bundle.fallbacks:
        about["notices"] = [f"the FMUs of {', '.join(bundle.fallbacks)} are not where the system file says "
                            "(relative to it); using the project's built ones"]
    write_results(out, specs, reports, seeds is not None, about)
    if plots and not interrupted:
        from .figures import write_sweep_figures
        write_sweep_figures(out, command)
    return about

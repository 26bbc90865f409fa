"""Carrying out a study: its cases and runs planned, every name and value checked
against the systems' FMUs before anything is launched, the runs carried out in run
processes (locally, or on the Dask cluster at ``scheduler``) with each run's folder
written as it finishes, then the study's report.  With ``resume`` the runs whose
folder holds a complete result for the same fingerprint are kept, not rerun.

All of a study's runs share one pool of run processes (or one cluster plugin),
whatever their cases and system files, so that the workers stay busy to the end.
"""
from __future__ import annotations

import contextlib
import dataclasses
import os
import time as clock
from pathlib import Path
from typing import Any

import numpy as np

from subjugator.errors import ConfigurationError
from subjugator.ssp.package import open_system

from .bundle import Bundle, collect, content_key
from .ensemble_executor import BATCH_SIZE, run_ensemble
from .executors import Job, Progress, run_dask, run_local
from .preflight import check_runs
from .records import completed, run_folder, write_run
from .runner import RunReport
from .study import ExecutorOptions, Finished, Run, Study, StudyOptions, Verdict


def run_study(study: Study, out: Path, options: StudyOptions,
              executor: ExecutorOptions) -> tuple[Finished, Verdict]:
    """Plan, check, run and report ``study`` into ``out``; returns what finished and the
    study's verdict (its report has been written, also after Ctrl-C: ``interrupted``)."""
    workers = _checked(executor)
    out = Path(out).resolve()
    planned = _numbered(study, options)
    runs = [run for _, case_runs in planned for run in case_runs]
    start = clock.perf_counter()
    with contextlib.ExitStack() as systems:
        bundles = _bundles(runs, systems)
        jobs = _jobs(runs, bundles, out, local=executor.scheduler is None)
        keys = {system: content_key(Path(system)) for system in bundles}
        fingerprints = {job.spec.index: job.spec.fingerprint(
            run.experiment, (keys[run.experiment.system], *sorted(set(job.identities.values()))))
            for job, run in zip(jobs, runs)}
        out.mkdir(parents=True, exist_ok=True)
        reports = _kept(runs, out, fingerprints) if executor.resume else {}
        resumed = set(reports)
        jobs = [job for job in jobs if job.spec.index not in reports]
        interrupted = _carry_out(jobs, runs, reports, out, fingerprints, list(bundles.values()), executor,
                                 workers, Progress(len(runs), executor.progress, len(reports), study.name))
    about = {"command": options.command,
             "executor": (f"dask {executor.scheduler}" if executor.scheduler else "local")
                         + (" ensemble" if executor.executor == "ensemble" else ""),
             "workers": None if executor.scheduler else workers, "interrupted": interrupted,
             "wall_time_s": clock.perf_counter() - start}
    notices = {system: [f"the FMUs of {', '.join(b.fallbacks)} are not where the system file says "
                        "(relative to it); using the project's built ones"]
               for system, b in bundles.items() if b.fallbacks}
    finished = Finished(out, options, planned, reports, about, resumed, notices)
    return finished, study.report(finished)


def _checked(executor: ExecutorOptions) -> int:
    if executor.workers is not None and executor.workers < 1:
        raise ConfigurationError(f"workers {executor.workers}: must be at least 1")
    if executor.batch_size is not None and executor.batch_size < 1:
        raise ConfigurationError(f"--batch-size {executor.batch_size}: must be at least 1")
    if executor.runs_per_process is not None and executor.runs_per_process < 1:
        raise ConfigurationError(f"--runs-per-process {executor.runs_per_process}: must be at least 1")
    return executor.workers or os.cpu_count() or 1


def _numbered(study: Study, options: StudyOptions) -> list[tuple[Any, list[Run]]]:
    """Each case and its runs, numbered through the study (the executors' index)."""
    planned: list[tuple[Any, list[Run]]] = []
    index = 0
    for case in study.cases(options):
        numbered = []
        for run in study.runs(case, options):
            numbered.append(dataclasses.replace(run, spec=dataclasses.replace(run.spec, index=index)))
            index += 1
        planned.append((case, numbered))
    return planned


def _bundles(runs: list[Run], systems: contextlib.ExitStack) -> dict[str, Bundle]:
    """Each system file's structure (open while the runs last: an .ssp is unpacked),
    its runs checked, and the files they need, by system file."""
    bundles: dict[str, Bundle] = {}
    by_system: dict[str, list[Run]] = {}
    for run in runs:
        by_system.setdefault(run.experiment.system, []).append(run)
    for system, group in by_system.items():
        if not Path(system).is_file():
            raise ConfigurationError(f"system {system}: no such file")
        structure = systems.enter_context(open_system(Path(system)))
        by_experiment: dict[Any, list[Run]] = {}
        for run in group:
            by_experiment.setdefault(dataclasses.replace(run.experiment, analysis=""), []).append(run)
        for experiment, members in by_experiment.items():
            check_runs(structure, [r.spec for r in members], experiment)
        bundles[system] = collect(structure, [r.spec for r in group])
    return bundles


def _jobs(runs: list[Run], bundles: dict[str, Bundle], out: Path, local: bool) -> list[Job]:
    jobs = []
    for run in runs:
        bundle = bundles[run.experiment.system]
        where = (lambda key, files=bundle.files: files[key]) if local else Path
        command = run.spec.command(run.experiment, run_folder(out / run.home, run.spec))
        made = bundle.task(run.spec, run.experiment, command, where)
        jobs.append(Job(run.spec, None, {}, made, bundle.digest) if isinstance(made, str)
                    else Job(run.spec, *made, digest=bundle.digest))
    return jobs


def _kept(runs: list[Run], out: Path, fingerprints: dict[int, str]) -> dict[int, RunReport]:
    """The runs an earlier attempt finished with the same fingerprint (--resume)."""
    by_home: dict[Any, list[Run]] = {}
    for run in runs:
        by_home.setdefault(run.home, []).append(run)
    kept: dict[int, RunReport] = {}
    for home, group in by_home.items():
        kept.update(completed(out / home, [r.spec for r in group], fingerprints))
    return kept


def _carry_out(jobs: list[Job], runs: list[Run], reports: dict[int, RunReport], out: Path,
               fingerprints: dict[int, str], bundles: list[Bundle], executor: ExecutorOptions, workers: int,
               bar: Progress) -> bool:
    """Run ``jobs``, each report's folder written and its figures kept in ``reports`` as it
    comes (the bulk, its path and arrays, only in its folder); returns whether Ctrl-C ended it."""
    def done(report: RunReport) -> None:
        run = runs[report.index]
        if report.status != "interrupted":
            write_run(out / run.home, run.spec, report, fingerprints[report.index])
            reports[report.index] = dataclasses.replace(report, path_columns=[], path=np.empty((0, 0)),
                                                        series=None, series_columns=[], arrays={}, record={})
        bar.update(report)

    try:
        size = (executor.batch_size or BATCH_SIZE) if executor.executor == "ensemble" else None
        if executor.scheduler:
            run_dask(jobs, executor.scheduler, bundles, done, size)
        elif size:
            run_ensemble(jobs, workers, done, executor.runs_per_process, size)
        else:
            run_local(jobs, workers, done, executor.runs_per_process)
    except KeyboardInterrupt:
        return True
    finally:
        bar.close()
    return False

"""The ensemble executor (``--executor ensemble``): a study's runs in batches, each batch
stepped together in one run process (orchestration/engine/ensemble.py), locally or as
one Dask task per batch.

A batch holds runs of one system and one experiment that differ only in their
parameters (the seeds and scales of a Monte Carlo study).  A run whose models cannot
share a process with others goes to the process executor instead, and one line on
stderr says which runs and why: an FMU that is not the project's own build (a third
party's, or one built elsewhere: the ensemble steps the project's model classes, which
must be what the FMU holds), or a model that talks to something outside the process
(the HIL and ROS 2 proxies).  A component replaced by another of the project's FMUs
(``controller=pd``) is batched with that FMU's model class.
"""
from __future__ import annotations

import sys
import tempfile
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from functools import cache
from pathlib import Path

from subjugator.catalog import FMU_SOURCES
from subjugator.paths import FMU_DIRECTORY

from .bundle import content_key
from .executors import Done, Job, _refused, run_local
from .pool import ProcessPool

#: Runs per batch: a 300 s run at the paper's 10 ms records 30,001 rows of about 100
#: columns (25 MB), all of a batch's held until its runs are analysed.
BATCH_SIZE = 32


@cache
def _project_key(model_identifier: str) -> str | None:
    """The content key of the project's own build of ``model_identifier``, if built."""
    path = Path(FMU_DIRECTORY) / f"{model_identifier}.fmu"
    return content_key(path) if path.is_file() else None


def model_identifiers(task) -> dict[str, str]:
    """The model identifier each component of ``task`` runs (a replacement's, if replaced)."""
    return {c.name: Path(task.replacements.get(c.name, c.source)).stem for c in task.system.components}


def why_not_batched(job: Job) -> str:
    """Why ``job`` cannot run in an ensemble ("" if it can)."""
    from subjugator.project_fmus import runs_outside
    known = {s.model_identifier for s in FMU_SOURCES}
    for component, identifier in model_identifiers(job.task).items():
        key = job.identities.get(identifier)
        if identifier not in known:
            return f"component {component!r} runs {identifier}, which is not one of the project's FMUs"
        if key is None or key != _project_key(identifier):
            return (f"component {component!r}: {identifier}.fmu is not the project's own build "
                    f"({FMU_DIRECTORY}), whose model classes an ensemble steps")
        if runs_outside(identifier):
            return f"component {component!r} ({identifier}) talks to a controller outside the process"
    return ""


def batches(jobs: list[Job], size: int = BATCH_SIZE,
            workers: int = 1) -> tuple[list[list[Job]], dict[str, list[Job]]]:
    """The jobs that can share a process, in batches of at most ``size`` runs of one system
    and experiment, as even as the count allows and at least ``workers`` of them while
    there are runs enough (each worker busy); and the others by the reason."""
    groups: dict[str, list[Job]] = {}
    apart: dict[str, list[Job]] = {}
    for job in jobs:
        reason = why_not_batched(job)
        if reason:
            apart.setdefault(reason, []).append(job)
        else:
            key = (job.digest, repr(job.task.experiment), sorted(model_identifiers(job.task).items()))
            groups.setdefault(repr(key), []).append(job)
    counts = {key: -(-len(group) // size) for key, group in groups.items()}
    while sum(counts.values()) < workers:        # too few batches for the workers: split the largest
        key = max(counts, key=lambda k: len(groups[k]) / counts[k])
        if len(groups[key]) <= counts[key]:
            break
        counts[key] += 1
    batched = []
    for key, group in groups.items():
        step = -(-len(group) // counts[key])
        batched += [group[i:i + step] for i in range(0, len(group), step)]
    return batched, apart


def say_apart(apart: dict[str, list[Job]]) -> None:
    """One line per reason: which runs go to run processes of their own, and why."""
    for reason, jobs in apart.items():
        print(f"subjugator: ensemble executor: {len(jobs)} run(s) (first {jobs[0].spec.run_id}) step in "
              f"run processes of their own: {reason}", file=sys.stderr)


def run_ensemble(jobs: list[Job], workers: int, done: Done, runs_per_process: int | None = None,
                 size: int = BATCH_SIZE) -> None:
    """``workers`` run processes, each stepping one batch at a time; the runs that cannot be
    batched then go to the process executor."""
    jobs = _refused(jobs, done)
    batched, apart = batches(jobs, size, workers)
    say_apart(apart)
    if batched:
        with tempfile.TemporaryDirectory(prefix="subjugator_ensemble_") as scratch:
            pool = ProcessPool(min(workers, len(batched)), Path(scratch), runs_per_process)
            executor = ThreadPoolExecutor(max_workers=workers)
            pending = {executor.submit(pool.run_ensemble, [j.task for j in batch],
                                       {k: v for j in batch for k, v in j.identities.items()})
                       for batch in batched}
            try:
                while pending:
                    finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                    for future in finished:
                        for report in future.result():
                            done(report)
            except KeyboardInterrupt:
                pool.close(kill=True)
                executor.shutdown(wait=True, cancel_futures=True)
                for future in pending:
                    if future.done() and not future.cancelled():
                        for report in future.result():
                            if report.status != "interrupted":
                                done(report)
                raise
            finally:
                executor.shutdown(wait=True)
                pool.close()
    rest = [job for group in apart.values() for job in group]
    if rest:
        run_local(rest, workers, done, runs_per_process)

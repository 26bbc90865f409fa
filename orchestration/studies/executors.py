"""Carrying out a study's runs: in reusable local run processes (.pool) or on a Dask
cluster (.cluster).  Either way every finished run comes back to the client as a
RunReport, handed to ``done`` in the client's main thread as it arrives; a run
never raises.  Ctrl-C ends the run processes and re-raises KeyboardInterrupt once
``done`` has seen every run that finished."""
from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import sys
import tempfile
import uuid
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from .bundle import Bundle
from .grid import RunSpec
from .pool import ProcessPool
from .runner import RunReport, RunTask, failed

Done = Callable[[RunReport], None]


@dataclass
class Job:
    """A planned run ready to go: its task and the FMUs it loads, or why it cannot run;
    ``digest``: its system's bundle (the system a cluster worker gives it)."""

    spec: RunSpec
    task: RunTask | None
    identities: dict[str, str]
    refusal: str = ""
    digest: str = ""


class Progress:
    """A tqdm bar on stderr (runs done, failed, rate, ETA), shown when stderr is a
    terminal or when asked."""

    def __init__(self, total: int, show: bool | None = None, initial: int = 0, name: str = "sweep") -> None:
        from tqdm import tqdm
        interactive = hasattr(sys.stderr, "isatty") and sys.stderr.isatty()
        self.failed = 0
        self.bar = tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True, file=sys.stderr,
                        disable=not (interactive if show is None else show), desc=name)

    def update(self, report: RunReport) -> None:
        if report.status == "failed":
            self.failed += 1
            self.bar.set_postfix_str(f"{self.failed} failed", refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def _refused(jobs: list[Job], done: Done) -> list[Job]:
    """Report the runs that cannot start (a missing replacement FMU); return the others."""
    for job in jobs:
        if job.task is None:
            done(failed(job.spec, job.refusal))
    return [job for job in jobs if job.task is not None]


def run_local(jobs: list[Job], workers: int, done: Done, runs_per_process: int | None = None) -> None:
    """``workers`` run processes, each reused for run after run."""
    jobs = _refused(jobs, done)
    with tempfile.TemporaryDirectory(prefix="subjugator_sweep_") as scratch:
        pool = ProcessPool(min(workers, max(1, len(jobs))), Path(scratch), runs_per_process)
        executor = ThreadPoolExecutor(max_workers=workers)
        pending = {executor.submit(pool.run, job.task, job.identities) for job in jobs}
        try:
            while pending:
                finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                for future in finished:
                    done(future.result())
        except KeyboardInterrupt:
            pool.close(kill=True)
            executor.shutdown(wait=True, cancel_futures=True)
            for future in pending:
                if future.done() and not future.cancelled() and future.result().status != "interrupted":
                    done(future.result())
            raise
        finally:
            executor.shutdown(wait=True)
            pool.close()


def run_dask(jobs: list[Job], scheduler: str, bundles: list[Bundle], done: Done,
             ensemble: int | None = None) -> None:
    """On the cluster at ``scheduler``: the files once per worker, the runs as tasks; with
    ``ensemble`` (a batch size), the runs that can share a process as one task per batch
    (ensemble_executor), the others one task each."""
    from distributed import Client, as_completed

    from .cluster import SweepFiles, run_batch_on_worker, run_on_worker

    jobs = _refused(jobs, done)
    batched: list[list[Job]] = []
    if ensemble:
        from .ensemble_executor import batches, say_apart
        with Client(scheduler) as client:
            workers = sum(client.nthreads().values())
        batched, apart = batches(jobs, ensemble, workers)
        say_apart(apart)
        jobs = [job for group in apart.values() for job in group]
    digest = hashlib.sha256(" ".join(sorted(b.digest for b in bundles)).encode()).hexdigest()[:16]
    sweep = f"subjugator-sweep-{digest}-{uuid.uuid4().hex[:8]}"
    with Client(scheduler) as client:
        threads = sum(client.nthreads().values())
        tasks_count = len(jobs) + len(batched)
        plugin = SweepFiles(bundles, sweep, share=min(1.0, tasks_count / threads) if threads else 1.0)
        specs = {f"{sweep}-{job.spec.index}": job.spec for job in jobs}
        futures = []
        try:
            client.register_plugin(plugin)      # inside: a set-up that fails on one worker is undone on all
            tasks = [dataclasses.replace(job.task, system=None) for job in jobs]   # each worker has it
            futures = client.map(run_on_worker, tasks, [job.identities for job in jobs],
                                 [job.digest for job in jobs], sweep=sweep, key=list(specs), pure=False)
            members = {}
            for batch in batched:
                key = f"{sweep}-batch-{batch[0].spec.index}"
                members[key] = [job.spec for job in batch]
                futures.append(client.submit(
                    run_batch_on_worker, [dataclasses.replace(job.task, system=None) for job in batch],
                    {k: v for job in batch for k, v in job.identities.items()}, batch[0].digest,
                    sweep=sweep, key=key, pure=False))
            for future in as_completed(futures):
                if future.status == "finished":
                    result = future.result()
                    for report in result if isinstance(result, list) else [result]:
                        done(report)
                else:                     # the task itself failed (a worker lost too often, ...)
                    error = future.exception()
                    for spec in members.get(future.key, [specs.get(future.key)]):
                        done(failed(spec, f"on the cluster: {type(error).__name__}: {error}"))
        except BaseException:           # Ctrl-C, or the client could not write a run: stop the rest
            client.cancel(futures)
            raise
        finally:
            with contextlib.suppress(ValueError):     # "does not exist": its registration failed
                client.unregister_worker_plugin(plugin.name)

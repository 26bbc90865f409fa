"""A study's runs on a Dask cluster that shares no filesystem with the client.

The study's files (each system and every FMU, named by content: .bundle) travel
once to every worker, in a worker plugin that writes them into the worker's
local directory; a worker that joins later gets them too.  Each task names its
system (by its bundle's digest) and its files by key, runs in one of the study's
reusable run processes on that worker (.pool: a crashing run takes its process
down, not the worker) and returns its RunReport, metrics and path included, which
the client writes.  Nothing in a task is a client path.  Each study (each
``subjugator sweep``, too) has a plugin and run processes of its own.

The client connects with ``distributed.Client(address)``, so a cluster secured as
Dask documents it (TLS through the ``distributed.comm.tls`` configuration or the
DASK_DISTRIBUTED__COMM__TLS__* variables) works unchanged.  The workers need this
toolkit installed (the same version): docs/clusters.md.
"""
from __future__ import annotations

import dataclasses
import math
import os
import pickle
import shutil
import threading
from pathlib import Path
from typing import Sequence

from distributed import WorkerPlugin, get_worker

from .bundle import Bundle, localised
from .pool import ProcessPool
from .runner import RunReport, RunTask

#: Under a worker's local directory: the studies' files, by key.
FILES = "subjugator-files"
SYSTEM = "system.pickle"

#: The worker's statistical profiler (distributed.worker.profile): it samples the task
#: threads every 10 ms, but a sweep's task thread only waits for its run process, so
#: during a sweep its samples show nothing and take CPU from the runs.
PROFILER = ("profile", "profile-cycle")

_pools: dict[tuple[str, str], ProcessPool] = {}    # (worker address, sweep) -> its run processes
_paused: dict[str, tuple[list, int]] = {}    # worker address -> (profiler callbacks paused, sweeps)
_pools_lock = threading.Lock()


def _write_once(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` unless it holds them already (atomic rename)."""
    if path.is_file() and path.stat().st_size == len(data):
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
    partial.write_bytes(data)
    os.replace(partial, path)


class SweepFiles(WorkerPlugin):
    """Carries a study's files to each worker and starts the study's run processes
    there; ends them when the study unregisters it.  Each study has its own plugin and
    run processes, so studies that share a cluster (or their files) do not end each
    other's runs."""

    def __init__(self, bundles: Sequence[Bundle], sweep: str, share: float) -> None:
        self.name = sweep
        self.share = share            # of each worker's threads that the runs will keep busy
        self.blobs = {key: path.read_bytes() for bundle in bundles for key, path in bundle.files.items()}
        self.systems = {bundle.digest: pickle.dumps(bundle.system) for bundle in bundles}
        self.paused_on: set[str] = set()     # the workers whose profiler this plugin holds paused

    def setup(self, worker) -> None:
        root = Path(worker.local_directory) / FILES
        for key, data in self.blobs.items():
            _write_once(root / key, data)
        for digest, system in self.systems.items():
            _write_once(root / digest / SYSTEM, system)
        pool = ProcessPool(worker.state.nthreads, Path(worker.local_directory) / "subjugator-runs" / self.name)
        with _pools_lock:
            _pools[worker.address, self.name] = pool
        _pause_profiler(worker)
        self.paused_on.add(worker.address)
        pool.start(math.ceil(self.share * len(pool.every)))      # they boot while the client submits

    def teardown(self, worker) -> None:
        with _pools_lock:
            pool = _pools.pop((worker.address, self.name), None)
        if pool is not None:
            pool.close(kill=True)      # by now the sweep has its results, or has given them up
            shutil.rmtree(pool.workdir, ignore_errors=True)    # what the runs printed, a crashed one's FMUs
        if worker.address in self.paused_on:
            self.paused_on.discard(worker.address)
            _resume_profiler(worker)


def _stop_profiler(worker, stopped: list) -> None:
    """Stop the profiler's callbacks that are running; add them to ``stopped``."""
    callbacks = getattr(worker, "periodic_callbacks", {})
    for name in PROFILER:
        pc = callbacks.get(name)
        if pc is not None and pc.is_running():
            pc.stop()
            stopped.append(pc)


def _pause_profiler(worker) -> None:
    """Stop the worker's profiler while sweeps are registered (counted, for overlapping sweeps)."""
    with _pools_lock:
        stopped, sweeps = _paused.get(worker.address, ([], 0))
        _stop_profiler(worker, stopped)
        _paused[worker.address] = (stopped, sweeps + 1)


def _hold_profiler(worker) -> None:
    """Stop the profiler again if it started after the sweeps' set-up: a worker that joins
    (or that its nanny restarts) sets its plugins up before it starts its timers."""
    with _pools_lock:
        if worker.address in _paused:
            _stop_profiler(worker, _paused[worker.address][0])


def _resume_profiler(worker) -> None:
    """Start the profiler again as it was, when the last registered sweep ends."""
    with _pools_lock:
        stopped, sweeps = _paused.pop(worker.address, ([], 1))
        if sweeps > 1:
            _paused[worker.address] = (stopped, sweeps - 1)
            return
    for pc in stopped:
        pc.start()


def run_on_worker(task: RunTask, identities: dict[str, str], digest: str, *, sweep: str) -> RunReport:
    """The Dask task: ``task``'s system (its bundle's ``digest``) and keys made files of
    this worker, then run in the study's run processes there; not run if the study's
    plugin has left the worker (the study ended or gave up before this task started)."""
    worker = get_worker()
    with _pools_lock:
        pool = _pools.get((worker.address, sweep))
    if pool is None:
        return ProcessPool.interrupted(task)
    _hold_profiler(worker)
    root = Path(worker.local_directory) / FILES
    system = pickle.loads((root / digest / SYSTEM).read_bytes())
    local = dataclasses.replace(task, system=localised(system, lambda key: root / key),
                                replacements={c: str(root / k) for c, k in task.replacements.items()})
    return pool.run(local, identities)


def run_batch_on_worker(tasks: list[RunTask], identities: dict[str, str], digest: str, *,
                        sweep: str) -> list[RunReport]:
    """The Dask task of the ensemble executor: ``tasks`` (one system, its bundle's ``digest``)
    made files of this worker as :func:`run_on_worker` does, then stepped together in one
    of the study's run processes there (runner.perform_ensemble)."""
    worker = get_worker()
    with _pools_lock:
        pool = _pools.get((worker.address, sweep))
    if pool is None:
        return [ProcessPool.interrupted(task) for task in tasks]
    _hold_profiler(worker)
    root = Path(worker.local_directory) / FILES
    system = localised(pickle.loads((root / digest / SYSTEM).read_bytes()), lambda key: root / key)
    local = [dataclasses.replace(task, system=system) for task in tasks]
    return pool.run_ensemble(local, identities)

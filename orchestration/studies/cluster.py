"""A sweep on a Dask cluster that shares no filesystem with the client.

The sweep's files (the system and every FMU, named by content: .bundle) travel
once to every worker, in a worker plugin that writes them into the worker's
local directory; a worker that joins later gets them too.  Each task names its
files by key, runs in a reusable run process of that worker (.pool: a crashing
run takes its process down, not the worker) and returns its RunReport, metrics
and path included, which the client writes.  Nothing in a task is a client path.

The client connects with ``distributed.Client(address)``, so a cluster secured as
Dask documents it (TLS through the ``distributed.comm.tls`` configuration or the
DASK_DISTRIBUTED__COMM__TLS__* variables) works unchanged.  The workers need this
toolkit installed (the same version): docs/clusters.md.
"""
from __future__ import annotations

import dataclasses
import os
import pickle
import threading
from pathlib import Path

from distributed import WorkerPlugin, get_worker

from .bundle import Bundle, localised
from .pool import ProcessPool
from .runner import RunReport, RunTask

#: Under a worker's local directory: the sweeps' files, by key.
FILES = "subjugator-files"
SYSTEM = "system.pickle"

_pools: dict[str, ProcessPool] = {}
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
    """Carries a sweep's files to each worker; ends the worker's run processes when
    the sweep unregisters it."""

    def __init__(self, bundle: Bundle) -> None:
        self.name = f"subjugator-sweep-{bundle.digest}"
        self.digest = bundle.digest
        self.blobs = {key: path.read_bytes() for key, path in bundle.files.items()}
        self.system = pickle.dumps(bundle.system)

    def setup(self, worker) -> None:
        root = Path(worker.local_directory) / FILES
        for key, data in self.blobs.items():
            _write_once(root / key, data)
        _write_once(root / self.digest / SYSTEM, self.system)

    def teardown(self, worker) -> None:
        with _pools_lock:
            pool = _pools.pop(worker.address, None)
        if pool is not None:
            pool.close()


def _worker_pool(worker) -> ProcessPool:
    with _pools_lock:
        pool = _pools.get(worker.address)
        if pool is None:
            workdir = Path(worker.local_directory) / "subjugator-runs"
            pool = _pools[worker.address] = ProcessPool(worker.state.nthreads, workdir)
        return pool


def run_on_worker(task: RunTask, digest: str, identities: dict[str, str]) -> RunReport:
    """The Dask task: ``task``'s keys made files of this worker, then run in its pool."""
    worker = get_worker()
    root = Path(worker.local_directory) / FILES
    system = pickle.loads((root / digest / SYSTEM).read_bytes())
    local = dataclasses.replace(task, system=localised(system, lambda key: root / key),
                                replacements={c: str(root / k) for c, k in task.replacements.items()})
    return _worker_pool(worker).run(local, identities)

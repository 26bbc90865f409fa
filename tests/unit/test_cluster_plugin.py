"""The sweep's worker plugin (orchestration/studies/cluster.py) pauses the Dask worker's
profiler while sweeps are registered on it, and leaves it as it found it."""
from __future__ import annotations

from types import SimpleNamespace

from subjugator.studies import cluster


class Callback:
    """Stands in for the tornado PeriodicCallback the worker keeps."""

    def __init__(self, running: bool) -> None:
        self.running = running

    def is_running(self) -> bool:
        return self.running

    def stop(self) -> None:
        self.running = False

    def start(self) -> None:
        self.running = True


def worker(profile: bool = True) -> SimpleNamespace:
    callbacks = {"profile": Callback(profile), "profile-cycle": Callback(profile), "heartbeat": Callback(True)}
    return SimpleNamespace(address="tcp://worker:1", periodic_callbacks=callbacks)


def running(w: SimpleNamespace) -> dict[str, bool]:
    return {name: pc.is_running() for name, pc in w.periodic_callbacks.items()}


def test_the_profiler_stops_with_the_first_sweep_and_starts_after_the_last() -> None:
    w = worker()
    cluster._pause_profiler(w)
    cluster._pause_profiler(w)                   # a second sweep on the same worker
    assert running(w) == {"profile": False, "profile-cycle": False, "heartbeat": True}
    cluster._resume_profiler(w)
    assert running(w) == {"profile": False, "profile-cycle": False, "heartbeat": True}
    cluster._resume_profiler(w)
    assert running(w) == {"profile": True, "profile-cycle": True, "heartbeat": True}
    assert w.address not in cluster._paused


def test_a_profiler_the_cluster_switched_off_stays_off() -> None:
    w = worker(profile=False)
    cluster._pause_profiler(w)
    cluster._resume_profiler(w)
    assert running(w) == {"profile": False, "profile-cycle": False, "heartbeat": True}


def test_a_worker_without_a_profiler_is_left_alone() -> None:
    w = SimpleNamespace(address="tcp://worker:2", periodic_callbacks={})
    cluster._pause_profiler(w)
    cluster._resume_profiler(w)
    assert w.periodic_callbacks == {} and w.address not in cluster._paused


def test_a_profiler_that_starts_after_the_set_up_is_stopped_at_the_next_task() -> None:
    """A worker that joins a running sweep (or that its nanny restarts) sets its plugins
    up before it starts its timers."""
    w = worker(profile=False)
    cluster._pause_profiler(w)
    for pc in w.periodic_callbacks.values():
        pc.start()                                # the worker starts its timers
    cluster._hold_profiler(w)                     # what each task does first
    assert running(w) == {"profile": False, "profile-cycle": False, "heartbeat": True}
    cluster._resume_profiler(w)
    assert running(w) == {"profile": True, "profile-cycle": True, "heartbeat": True}


def plugin(name: str) -> cluster.SweepFiles:
    bundle = SimpleNamespace(digest="d" * 16, files={}, system=None)
    return cluster.SweepFiles([bundle], name, share=1.0)


def test_a_plugin_that_was_never_set_up_leaves_the_profiler_to_the_others() -> None:
    w = worker()
    w.address = "tcp://worker:3"
    cluster._pause_profiler(w)                    # another sweep's
    plugin("never-set-up").teardown(w)            # e.g. its set-up failed before pausing
    assert running(w)["profile"] is False and cluster._paused[w.address][1] == 1
    cluster._resume_profiler(w)
    assert running(w)["profile"] is True


def test_a_task_after_its_sweeps_plugin_left_starts_nothing(monkeypatch, tmp_path) -> None:
    w = SimpleNamespace(address="tcp://worker:4", local_directory=str(tmp_path), periodic_callbacks={})
    monkeypatch.setattr(cluster, "get_worker", lambda: w)
    task = SimpleNamespace(spec=SimpleNamespace(index=7, run_id="r0007"))
    report = cluster.run_on_worker(task, {}, sweep="gone", digest="d" * 16)
    assert (report.index, report.status) == (7, "interrupted")
    assert list(tmp_path.iterdir()) == []         # no run process, no folder

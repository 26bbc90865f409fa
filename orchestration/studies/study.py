"""What a study is: its cases, then its runs, then its tables and figures from the
finished runs.  Every study, named (orchestration/studies/catalogue/, ``subjugator
study NAME``) or not (``subjugator sweep``), is carried out by the same machinery
(.launch): every run in a run process, locally or on a Dask cluster, its folder
written as it finishes, ``--resume`` keeping the finished ones.  A study only plans
and reports; it never runs a simulation itself.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path, PurePath
from typing import Any, Protocol, Sequence

from subjugator.errors import ConfigurationError
from subjugator.paths import FMU_DIRECTORY, SYSTEMS_DIRECTORY

from .grid import Experiment, RunSpec
from .runner import COMPLETE, RunReport


@dataclass(frozen=True)
class Run:
    """One run of a study: what it sets, what it simulates and measures, and ``home``,
    the folder of its case's tables (relative to the study's output folder; its run
    folder is ``home/runs/<run id>``, records.run_folder)."""

    spec: RunSpec
    experiment: Experiment
    home: PurePath = PurePath(".")


@dataclass(frozen=True)
class StudyOptions:
    """How the user asked for a study: shorter (``quick``, ``stop_time``, ``seeds``: a
    study refuses those it has no use for), from which files, with or without figures."""

    quick: bool = False
    stop_time: float | None = None          # s, every run's, instead of the study's
    seeds: int | None = None                # noise seeds per point, instead of the study's
    systems: Path = SYSTEMS_DIRECTORY       # where the study's system files are read
    fmu_dir: Path = FMU_DIRECTORY           # where FMU aliases (controller=pd) are found
    plots: bool = True
    command: str = ""                       # as the user typed it, for the records and figures


@dataclass(frozen=True)
class ExecutorOptions:
    """Where and how the runs are carried out: ``workers`` local run processes (None:
    one per core) or the Dask cluster at ``scheduler``."""

    workers: int | None = None
    scheduler: str | None = None
    resume: bool = False
    progress: bool | None = None            # the bar: None, when stderr is a terminal
    runs_per_process: int | None = None
    #: "local": one run at a time per run process; "ensemble": batches of ``batch_size``
    #: runs stepped together in one (ensemble_executor), locally or on the cluster.
    executor: str = "local"
    batch_size: int | None = None


@dataclass
class Finished:
    """What a study's report is given: each case with its runs (numbered through the
    study: ``run.spec.index``), the report of every run that finished (now, or before
    with --resume), and the study's record (executor, counts, wall time, notices)."""

    out: Path
    options: StudyOptions
    cases: list[tuple[Any, list[Run]]]
    reports: dict[int, RunReport]
    about: dict
    resumed: set[int] = field(default_factory=set)
    notices: dict[str, list[str]] = field(default_factory=dict)    # system file -> what the user should know

    @property
    def interrupted(self) -> bool:
        return bool(self.about.get("interrupted"))

    def folder(self, run: Run) -> Path:
        """The folder of ``run``'s case (its tables; its run folder is under runs/)."""
        return self.out / run.home

    def record(self, runs: Sequence[Run]) -> dict:
        """The study's record for ``runs`` alone (a case's sweep.json): their counts, the
        study's executor, wall time and the notices of their system files."""
        reports = [self.reports[r.spec.index] for r in runs if r.spec.index in self.reports]
        about = {"command": self.about["command"], "executor": self.about["executor"],
                 "workers": self.about["workers"], "runs": len(runs),
                 "failed": sum(r.status not in COMPLETE for r in reports),
                 "tracking_lost": sum(r.status == "tracking_lost" for r in reports),
                 "resumed": sum(r.spec.index in self.resumed for r in runs),
                 "not_run": len(runs) - len(reports), "interrupted": self.interrupted,
                 "wall_time_s": self.about["wall_time_s"]}
        notices = [n for system in dict.fromkeys(r.experiment.system for r in runs)
                   for n in self.notices.get(system, [])]
        if notices:
            about["notices"] = notices
        return about


def shown(path: Path) -> Path:
    """``path`` as the user would type it: relative to the working folder when inside it."""
    try:
        return path.relative_to(Path.cwd())
    except ValueError:
        return path


@dataclass
class Verdict:
    """What the study's report found: the lines to print, and whether the study passed
    (its runs complete and, for a study with targets, the targets met)."""

    lines: list[str]
    passed: bool


class Study(Protocol):
    """A study: ``cases`` from the user's options, each case's ``runs``, and its
    ``report``: the tables and figures, from the finished runs' reports and folders."""

    name: str           # as `subjugator study NAME` takes it
    summary: str        # one line: what it is (subjugator study --list)
    out: str            # its output folder unless --out says otherwise

    def cases(self, options: StudyOptions) -> Sequence[Any]: ...

    def runs(self, case: Any, options: StudyOptions) -> list[Run]: ...

    def report(self, finished: Finished) -> Verdict: ...


def refuse(study: str, options: StudyOptions, *, quick: bool = False, stop_time: bool = False,
           seeds: bool = False) -> None:
    """One clear line for an option the study has no use for (those it takes are True)."""
    given = {"--quick": options.quick and not quick, "--stop-time": options.stop_time is not None and not stop_time,
             "--seeds": options.seeds is not None and not seeds}
    for option, wrong in given.items():
        if wrong:
            raise ConfigurationError(f"study {study}: it has no use for {option}")


def system_file(name: str, options: StudyOptions) -> str:
    """A study's system file: ``name`` under the systems folder (or a path as given)."""
    path = Path(name)
    return str(path if path.is_absolute() else (options.systems / path).resolve())

"""``subjugator study NAME``: one of the project's studies (``subjugator study --list``),
on the local run processes or a Dask cluster, resumable; and the options and the
ending that it shares with ``subjugator sweep`` (an unnamed study)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from subjugator.errors import ConfigurationError
from subjugator.paths import FMU_DIRECTORY, SYSTEMS_DIRECTORY

from . import options

if TYPE_CHECKING:      # the studies' modules load when a study runs, so that every other command starts sooner
    from subjugator.studies.study import ExecutorOptions, Finished, Verdict

DESCRIPTION = """Run a study of the project: its cases, every run in a run process (--workers N
locally, or on the Dask cluster at --scheduler, docs/clusters.md), each run's
folder written as it finishes (OUT/.../runs/<id>/), then its tables and figures in
OUT (default: the study's folder, shown by --list).  --resume keeps the runs
that OUT already holds complete and runs only the others; Ctrl-C stops it
(exit 130), and --resume finishes it.  Exit 0: every run complete (and, for a study
with targets, every target met); 1: otherwise; 2: refused before anything ran."""


def add_execution_options(parser: argparse.ArgumentParser, *, out_default: str | None = None) -> None:
    """--workers, --runs-per-process, --scheduler, --resume, --progress, --no-plots, --out
    (``out_default``: the folder; None: the study's own, which --list names)."""
    parser.add_argument("--workers", type=int, default=None,
                        help="local parallel runs (default: the number of cores)")
    parser.add_argument("--executor", choices=("local", "ensemble"), default="local",
                        help="local: each run alone in a run process; ensemble: runs of one system "
                             "and experiment stepped together in batches, one batch per run process "
                             "(or per Dask task with --scheduler); runs that cannot be batched go "
                             "to run processes of their own, with one line saying why")
    parser.add_argument("--batch-size", type=int, default=None, metavar="N",
                        help="runs per ensemble batch (default 32; --executor ensemble)")
    parser.add_argument("--runs-per-process", type=int, default=None, metavar="N",
                        help="replace each run process after N runs (1: a fresh process per run; "
                             "default: reuse it for every run)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run on this Dask distributed scheduler (tcp:// or tls://; no shared "
                             "filesystem needed, docs/clusters.md) instead of local processes")
    parser.add_argument("--resume", action="store_true",
                        help="keep the runs that OUT already holds complete; run only the others")
    parser.add_argument("--progress", action="store_true",
                        help="show the progress bar even when stderr is not a terminal")
    parser.add_argument("--no-plots", action="store_true", help="skip the figures")
    parser.add_argument("--out", default=out_default,
                        help="output directory (default: " + (out_default or "the study's, see --list") + ")")


def executor_options(args: argparse.Namespace) -> ExecutorOptions:
    from subjugator.studies.study import ExecutorOptions
    return ExecutorOptions(args.workers, args.scheduler, args.resume, True if args.progress else None,
                           args.runs_per_process, args.executor, args.batch_size)


def conclude(command: str, finished: Finished, verdict: Verdict) -> int:
    """Print the study's notices and lines; 130 if interrupted, 1 if it did not pass."""
    for notice in dict.fromkeys(n for found in finished.notices.values() for n in found):
        print(f"subjugator {command}: notice: {notice}", file=sys.stderr)
    if finished.interrupted:
        print(f"subjugator {command}: interrupted; {'; '.join(verdict.lines)} (--resume runs the rest)",
              file=sys.stderr)
        return 130
    for line in verdict.lines:
        print(line)
    return 0 if verdict.passed else 1


def command_study(args: argparse.Namespace) -> int:
    from subjugator.studies.catalogue import find, studies
    if args.list:
        known = studies()
        width = max(map(len, known))
        for name, study in known.items():
            print(f"{name:<{width}}  {study.summary} ({study.out})")
        return 0
    if not args.name:
        raise ConfigurationError("name a study (subjugator study --list names them all)")
    study = find(args.name)
    from subjugator.studies.launch import run_study
    from subjugator.studies.study import StudyOptions

    chosen = StudyOptions(args.quick, args.stop_time, args.seeds, Path(args.systems), Path(args.fmu_dir),
                          not args.no_plots, options.invocation())
    finished, verdict = run_study(study, Path(args.out or study.out), chosen, executor_options(args))
    return conclude("study", finished, verdict)


def register(commands) -> None:
    study = commands.add_parser("study", help="run one of the project's studies (subjugator study --list)",
                                description=DESCRIPTION, formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="examples:\n  subjugator study --list\n  subjugator study realism --quick "
                                       "--out out/realism\n  subjugator study robustness --workers 2 --resume\n"
                                       "  subjugator study montecarlo --scheduler tls://scheduler:8786")
    study.add_argument("name", nargs="?", help="the study (subjugator study --list)")
    study.add_argument("--list", action="store_true", help="name every study, one line each, and stop")
    study.add_argument("--quick", action="store_true", help="the study's short variant, if it has one")
    study.add_argument("--stop-time", type=float, default=None, metavar="SECONDS",
                       help="end every run at this time, s, instead of the study's")
    study.add_argument("--seeds", type=int, default=None, metavar="N",
                       help="noise seeds per grid point instead of the study's (its sweeps only)")
    study.add_argument("--systems", default=str(SYSTEMS_DIRECTORY), metavar="DIR",
                       help="where the study's system files are read")
    study.add_argument("--fmu-dir", default=str(FMU_DIRECTORY), metavar="DIR",
                       help="where FMU aliases (controller=pd) are found")
    add_execution_options(study)
    study.set_defaults(handler=command_study)

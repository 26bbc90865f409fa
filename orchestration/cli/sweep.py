"""``subjugator sweep``: a grid of parameter values over a system, in parallel: a study
of one case, carried out by the machinery of every study (orchestration/studies/launch.py)."""
from __future__ import annotations

import argparse
import ast
import importlib.util
from pathlib import Path

from subjugator.errors import ConfigurationError
from subjugator.reports.metrics import TRACKING_BOUND_M
from subjugator.studies.grid import SEED_KEY

from . import options
from .study import add_execution_options, conclude, executor_options


def _sweep_doc() -> str:
    """orchestration/studies/sweep.py's docstring, the command's help, read without
    importing the sweep's modules (they load when a sweep runs, so every other
    command starts sooner)."""
    spec = importlib.util.find_spec("subjugator.studies.sweep")
    return ast.get_docstring(ast.parse(Path(spec.origin).read_text(encoding="utf-8"))) or ""


def _keep_filters(items: list[str]) -> list[dict[str, str]]:
    filters = []
    for item in items:
        pairs = {}
        for part in item.split(","):
            key, sep, value = part.partition("=")
            if not sep:
                raise ConfigurationError(f"--keep-timeseries {item!r}: expected KEY=VALUE[,KEY=VALUE]")
            pairs[key.strip()] = value.strip()
        filters.append(pairs)
    return filters


def command_sweep(args: argparse.Namespace) -> int:
    """Exit 0: every run succeeded; 1: some failed; 130: interrupted (tables written)."""
    if args.replace:
        raise ConfigurationError("--replace: a sweep replaces components through its grid, "
                                 "e.g. --grid controller=smc,pd")
    from subjugator.studies.launch import run_study
    from subjugator.studies.study import StudyOptions
    from subjugator.studies.sweep import sweep_study

    study = sweep_study(args.grid, system=Path(args.system).resolve(), seeds=args.seeds, stop_time=args.stop_time,
                        step=args.step, fixed=tuple(options.pairs(args.set, "--set").items()),
                        keep=tuple(_keep_filters(args.keep_timeseries)), algorithm=args.algorithm,
                        tracking_bound=args.tracking_bound, plots=not args.no_plots)
    chosen = StudyOptions(fmu_dir=Path(args.fmu_dir), plots=not args.no_plots, command=options.invocation())
    finished, verdict = run_study(study, Path(args.out), chosen, executor_options(args))
    return conclude("sweep", finished, verdict)


def register(commands) -> None:
    sweep = commands.add_parser("sweep", help="run a grid of parameter values, in parallel",
                                description=_sweep_doc(), formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="examples:\n  subjugator sweep --grid plant.hydro_scale=0.5,1,2 --grid controller=smc,pd "
                                       "--out out/sweep\n  subjugator sweep --grid plant.hydro_scale=0.6,1,4 --seeds 20 "
                                       "--workers 2 --out out/montecarlo\n  subjugator sweep --grid plant.hydro_scale=0.6,1,4 "
                                       "--scheduler tls://scheduler:8786 --out out/cluster")
    sweep.add_argument("--grid", action="append", required=True, metavar="NAME=V1,V2,...",
                       help="a grid axis: component.variable, a+b (move together), or a component "
                            "and FMU aliases (controller=smc,pd); repeatable, first varies slowest")
    options.add_system_options(sweep)
    sweep.add_argument("--seeds", type=int, default=None, metavar="N",
                       help=f"repeat every grid point over {SEED_KEY} = 0..N-1; writes summary.csv "
                            "(mean, std, 95%% confidence interval)")
    sweep.add_argument("--keep-timeseries", action="append", default=[], metavar="KEY=V[,KEY=V]",
                       help="keep the full timeseries.csv of the runs that match (repeatable)")
    sweep.add_argument("--tracking-bound", type=float, default=None, metavar="METRES",
                       help="as subjugator run's: a run whose true position error after settling exceeds it "
                            "has status tracking_lost in the tables (default "
                            f"{TRACKING_BOUND_M:g} m; inf: not checked); it does not change the exit status")
    add_execution_options(sweep, out_default=options.default_out("sweep"))
    sweep.set_defaults(handler=command_sweep)

"""``subjugator sweep``: a grid of parameter values over a system, in parallel."""
from __future__ import annotations

import argparse
import ast
import importlib.util
import sys
from pathlib import Path

from orchestration.errors import ConfigurationError
from orchestration.reports.metrics import TRACKING_BOUND_M
from orchestration.studies.grid import SEED_KEY, parse_grid

from . import options


def _sweep_doc() -> str:
    """orchestration/studies/sweep.py's docstring, the command's help, read without
    importing the sweep's modules (they load when a sweep runs, so every other
    command starts sooner)."""
    spec = importlib.util.find_spec("orchestration.studies.sweep")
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
    from orchestration.studies.sweep import run_sweep

    if args.runs_per_process is not None and args.runs_per_process < 1:
        raise ConfigurationError(f"--runs-per-process {args.runs_per_process}: must be at least 1")
    about = run_sweep(parse_grid(args.grid), system=Path(args.system).resolve(), out=Path(args.out).resolve(),
                      fmu_dir=Path(args.fmu_dir), seeds=args.seeds, stop_time=args.stop_time, step=args.step,
                      fixed=tuple(options.pairs(args.set, "--set").items()),
                      keep=tuple(_keep_filters(args.keep_timeseries)), algorithm=args.algorithm,
                      workers=args.workers, scheduler=args.scheduler, plots=not args.no_plots,
                      resume=args.resume, progress=True if args.progress else None,
                      runs_per_process=args.runs_per_process, command=options.invocation(),
                      tracking_bound=args.tracking_bound)
    for notice in about.get("notices", []):
        print(f"subjugator sweep: notice: {notice}", file=sys.stderr)
    table = Path(args.out) / "table.csv"
    summary = (f"{table}: {about['runs']} runs, {about['failed']} failed"
               + (f", {about['tracking_lost']} lost the path" if about["tracking_lost"] else "")
               + (f", {about['resumed']} kept from before" if about["resumed"] else "")
               + (f", {about['not_run']} not run" if about["not_run"] else "")
               + f", {about['wall_time_s']:.1f} s")
    if about["interrupted"]:
        print(f"subjugator sweep: interrupted; {summary} (--resume runs the rest)", file=sys.stderr)
        return 130
    print(summary)
    return 1 if about["failed"] else 0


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
    sweep.add_argument("--workers", type=int, default=None,
                       help="local parallel runs (default: the number of cores)")
    sweep.add_argument("--runs-per-process", type=int, default=None, metavar="N",
                       help="replace each run process after N runs (1: a fresh process per run; "
                            "default: reuse it for every run)")
    sweep.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run on this Dask distributed scheduler (tcp:// or tls://; no shared "
                            "filesystem needed, docs/clusters.md) instead of local processes")
    sweep.add_argument("--resume", action="store_true",
                       help="keep the runs that OUT already holds complete; run only the others")
    sweep.add_argument("--progress", action="store_true",
                       help="show the progress bar even when stderr is not a terminal")
    sweep.add_argument("--keep-timeseries", action="append", default=[], metavar="KEY=V[,KEY=V]",
                       help="keep the full timeseries.csv of the runs that match (repeatable)")
    sweep.add_argument("--tracking-bound", type=float, default=None, metavar="METRES",
                       help="as subjugator run's: a run whose true position error after settling exceeds it "
                            "has status tracking_lost in the tables (default "
                            f"{TRACKING_BOUND_M:g} m; inf: not checked); it does not change the exit status")
    sweep.add_argument("--no-plots", action="store_true", help="skip the figures")
    sweep.add_argument("--out", default=options.default_out("sweep"), help="output directory")
    sweep.set_defaults(handler=command_sweep)

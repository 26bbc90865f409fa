"""``subjugator run`` and ``subjugator paper``: one system run, and the paper's results."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from orchestration.engine.algorithms import Algorithm, algorithm_named
from orchestration.engine.cosimulation import CoSimulation
from orchestration.engine.pacing import WallClockPacer
from orchestration.engine.result import RunResult
from orchestration.errors import ConfigurationError
from orchestration.process import subjugator_command
from orchestration.project_fmus import project_fmus
from orchestration.reports.files import (DEFAULT_FORMAT, DEFAULT_OUTPUT_INTERVAL_S, FORMATS, clear_run_outputs,
                                         interval_steps, select_columns, write_json, write_timeseries)
from orchestration.reports.metrics import (REVERSAL_THRESHOLD_N, TRACKING_BOUND_M, checked_tracking_bound,
                                          run_metrics)
from orchestration.ssp.package import open_system

from . import options, progress

DEFAULT_OUT = Path("out")
#: Setting every boundary layer to zero gives the sign function of eq 21.
SIGN_FUNCTION = [f"controller.phi_{d}=0" for d in "uvwpqr"]


def command_run(args: argparse.Namespace) -> int:
    command = options.invocation()
    bound = checked_tracking_bound(getattr(args, "tracking_bound", TRACKING_BOUND_M))   # exit 2 before running
    out = Path(args.out)
    algorithm = algorithm_named(args.algorithm)
    pacer = WallClockPacer(args.real_time) if args.real_time is not None else None
    result, every = _simulate(args, algorithm, pacer)
    for notice in result.notices:
        print(f"subjugator run: notice: {notice}", file=sys.stderr)
    series = out / f"timeseries{FORMATS[args.format]}"
    if len(result.data):
        write_timeseries(result, series, every=every, record=_record_patterns(args.record))
    metrics = run_metrics(result, command, algorithm.name, bound, args.reversal_threshold)
    if pacer is not None:
        metrics.update(pacer.summary())
    write_json(metrics, out / "metrics.json")
    report_fmu_messages(result.messages, out / "fmu_log.txt")
    if result.ok and not args.no_plots:
        from orchestration.reports.plots import write_figures   # matplotlib: 1-2 s to import, only when plotting
        write_figures(result, out, command)
    if not result.ok:
        kept = f"; {result.steps} steps kept in {series}" if len(result.data) else ""
        if "error_details" in metrics:
            kept += f" (every problem in {out / 'metrics.json'})"
        print(f"subjugator run: failed: {metrics['error']}{kept}", file=sys.stderr)
        # docs/errors.md: 2 refused before running (system file, --set, --bound), 1 the run failed.
        return (130 if isinstance(result.error, KeyboardInterrupt) else
                2 if isinstance(result.error, ConfigurationError) else 1)
    if metrics["status"] == "tracking_lost":      # docs/errors.md: exit 4
        print(f"subjugator run: {metrics['tracking_lost']}", file=sys.stderr)
        return 4
    print(f"{out / 'metrics.json'}: settling {metrics.get('settling_time_s')} s, "
          f"wall {metrics['wall_time_s']:.2f} s for {metrics['steps']} steps")
    return 0


def _simulate(args: argparse.Namespace, algorithm: Algorithm, pacer: WallClockPacer | None) -> tuple[RunResult, int]:
    """The run, and how many steps one output interval spans; a refusal is a failed result."""
    with open_system(args.system) as system:
        simulation = CoSimulation(system, algorithm=algorithm, step_size=args.step,
                                  stop_time=args.stop_time, parameters=options.pairs(args.set, "--set"),
                                  replacements=options.replacements(args.replace, Path(args.fmu_dir)),
                                  bounds=options.bounds(args.bound, args.bounds),
                                  strict_bindings=args.strict_bindings, observers=[pacer] if pacer else [],
                                  library=project_fmus())
        if progress.wanted(args.progress):
            simulation.observers.append(progress.RunBar(f"run {Path(args.system).name}", simulation.step_size))
        Path(args.out).mkdir(parents=True, exist_ok=True)
        clear_run_outputs(Path(args.out))
        try:
            every = interval_steps(args.output_interval, simulation.step_size)
            execution = simulation.prepare()
            select_columns(["time", *simulation.output_signals()], _record_patterns(args.record))
            return simulation.run(execution), every
        except ConfigurationError as error:     # refused before the first step
            simulation.release()
            return simulation.refused(error), 1


def _record_patterns(items: list[str]) -> list[str]:
    """--record a.x,b.* --record c.y: the signal patterns to write."""
    return [p.strip() for item in items for p in item.split(",") if p.strip()]


def report_fmu_messages(messages: dict[str, list], path: Path) -> None:
    """Keep every FMU message in ``path``; tell the user about warnings in one line each.

    A warning (a missed HIL deadline, say) does not stop the run, so it would
    otherwise go unseen: each component's count and first text go to stderr.
    """
    lines = [f"{name}\t{m.status}\t{m.category}\t{m.text}" for name, kept in messages.items() for m in kept]
    if lines:
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    for name, kept in messages.items():
        warnings_ = [m.text for m in kept if m.status == "warning"]
        if warnings_:
            print(f"subjugator run: {name} logged {len(warnings_)} warning(s), the first: "
                  f"{warnings_[0]} (all in {path})", file=sys.stderr)


def command_paper(args: argparse.Namespace) -> int:
    """The default run and its sign-function twin, each in its own process."""
    import subprocess
    out = Path(args.out)
    common = (["--stop-time", repr(args.stop_time)] if args.stop_time is not None else []) + \
        (["--progress"] if args.progress else [])
    runs = [("", ["--no-plots"] if args.no_plots else []),
            ("sign_function", ["--no-plots"] + [x for s in SIGN_FUNCTION for x in ("--set", s)])]
    for sub, extra in runs:
        target = out / sub if sub else out
        code = subprocess.call(subjugator_command("run", "--out", str(target), *common, *extra))
        if code:
            return code
    smooth = json.loads((out / "metrics.json").read_text())
    sign = json.loads((out / "sign_function" / "metrics.json").read_text())
    ratio = smooth["thrust_total_variation_N_per_s"] / sign["thrust_total_variation_N_per_s"]
    write_json({"command": "subjugator paper --out " + str(args.out),
                "thrust_total_variation_boundary_layer_N_per_s": smooth["thrust_total_variation_N_per_s"],
                "thrust_total_variation_sign_function_N_per_s": sign["thrust_total_variation_N_per_s"],
                "ratio": ratio}, out / "chattering.json")
    print(f"boundary layer / sign function total variation of thrust: {ratio:.4f}")
    return 0


def register(commands) -> None:
    run = commands.add_parser("run", help="run a system (default: the paper's scenario)",
                              formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                              epilog="examples: subjugator run --set plant.hydro_scale=0.6 --out out/scale06; "
                                     "subjugator run --replace controller=pd --record plant.*,guidance.*_d "
                                     "--format csv --out out/pd; subjugator run --bound plant.pitch=1.4 --stop-time 60")
    options.add_system_options(run)
    run.add_argument("--bound", action="append", default=[], metavar="COMPONENT.OUTPUT=LIMIT",
                     help="stop the run when |signal| exceeds LIMIT (SI units), e.g. plant.pitch=1.4 "
                          "(repeatable; non-finite values always stop it)")
    run.add_argument("--bounds", action="append", default=[], metavar="FILE",
                     help='JSON file of bounds, {"plant.pitch": 1.4, ...}; --bound overrides it')
    run.add_argument("--tracking-bound", type=float, default=TRACKING_BOUND_M, metavar="METRES",
                     help="true position error after settling above which the vehicle has lost the path: "
                          "status tracking_lost, exit 4 (inf: not checked)")
    run.add_argument("--strict-bindings", action="store_true",
                     help="refuse a system-file parameter binding that a replacement FMU has no parameter for "
                          "(default: drop it with a notice)")
    run.add_argument("--out", default=str(DEFAULT_OUT),
                     help="output directory (the toolkit's files of an earlier run there are replaced)")
    run.add_argument("--format", choices=tuple(FORMATS), default=DEFAULT_FORMAT,
                     help="time series file: parquet (compact; pandas.read_parquet, MATLAB parquetread) or csv "
                          "(17 significant digits)")
    run.add_argument("--output-interval", type=float, default=None, metavar="SECONDS",
                     help="write one row every SECONDS, a multiple of the step (0: every step; the metrics "
                          f"use every step whatever it is); default: about {DEFAULT_OUTPUT_INTERVAL_S:g} s "
                          "(the nearest whole number of steps)")
    run.add_argument("--record", action="append", default=[], metavar="SIGNALS",
                     help="write only these signals: comma-separated component.output names, wildcards "
                          "allowed (plant.*,guidance.x_d); default: every output (metrics use them all)")
    run.add_argument("--progress", action="store_true", help="show the progress bar even when stderr is not a terminal")
    run.add_argument("--no-plots", action="store_true", help="skip the figures")
    run.add_argument("--reversal-threshold", type=float, default=REVERSAL_THRESHOLD_N, metavar="N",
                     help="a motor force change larger than this within one step counts as a reversal "
                          "in metrics.json")
    run.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None, metavar="FACTOR",
                     help="pace steps to the wall clock: 1 (the default) = real time, 2 = twice as fast")
    run.set_defaults(handler=command_run)

    paper = commands.add_parser("paper", help="the paper's results: default run and sign-function run",
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                epilog="example: subjugator paper --stop-time 60 --out out/paper60")
    paper.add_argument("--out", default="results/paper", help="output directory")
    paper.add_argument("--stop-time", type=float, default=None, metavar="SECONDS",
                       help="end of both runs, s; default: the paper's 300 s")
    paper.add_argument("--no-plots", action="store_true", help="skip the figures")
    paper.add_argument("--progress", action="store_true", help="progress bars even when stderr is not a terminal")
    paper.set_defaults(handler=command_paper)

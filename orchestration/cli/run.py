"""``subjugator run`` and ``subjugator paper``: one system run, and the paper's results."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from subjugator.engine.algorithms import Algorithm, algorithm_named
from subjugator.engine.cosimulation import CoSimulation
from subjugator.engine.manipulators import ParameterOverrides, settable_names
from subjugator.engine.pacing import WallClockPacer
from subjugator.errors import ConfigurationError, ReplacementError
from subjugator.process import subjugator_command
from subjugator.project_fmus import project_fmus
from subjugator.reports.figure_worker import FigureError, FigureWorker
from subjugator.reports.files import (BAG_FOLDER, DEFAULT_FORMAT, DEFAULT_OUTPUT_INTERVAL_S, FIGURE_FILES, FORMATS,
                                         check_output_folder, clear_run_outputs, figure_files, figure_name,
                                         interval_steps, select_columns, write_json, write_timeseries)
from subjugator.reports.metrics import (REVERSAL_THRESHOLD_N, TRACKING_BOUND_M, checked_tracking_bound,
                                          run_metrics)
from subjugator.reports.provenance import run_provenance, signal_descriptions
from subjugator.ssp.package import open_system

from . import options, progress

DEFAULT_OUT = options.default_out("run")
#: --format mcap: the rosbag2 folder (orchestration/ros2/bag.py) beside a Parquet time series,
#: which plot, compare and export read.
MCAP = "mcap"
RUN_FORMATS = (*FORMATS, MCAP)
#: Setting every boundary layer to zero gives the sign function of eq 21.
SIGN_FUNCTION = [f"controller.phi_{d}=0" for d in "uvwpqr"]
#: What `subjugator paper` writes besides its two runs' files (the second run in its own subfolder).
PAPER_OUTPUTS = ("chattering.json",)
SIGN_FUNCTION_FOLDER = "sign_function"


def command_run(args: argparse.Namespace) -> int:
    """Refusals (exit 2) come before anything is written; the run then replaces the
    folder's run outputs.  Exit 0 ok, 1 failed, 4 not on the path, 130 interrupted."""
    if args.list_parameters or args.list_signals:
        return list_parameters(args)
    command = options.invocation()
    out = Path(args.out)
    check_output_folder(out, force=args.force)
    drawn = None if args.no_plots or args.check else figure_files(args.plots)
    figures = None if drawn is None else FigureWorker(out, command, drawn)
    if figures is not None and args.real_time is None:
        figures.start()                            # matplotlib loads while the system does
    try:
        return _run(args, command, out, figures)
    finally:
        if figures is not None:
            figures.cancel()                       # a no-op once finished


def _run(args: argparse.Namespace, command: str, out: Path, figures: FigureWorker | None) -> int:
    """The run of ``command_run``, its figures drawn by ``figures`` (None: none)."""
    bound = checked_tracking_bound(args.tracking_bound)
    algorithm = algorithm_named(args.algorithm)
    pacer = WallClockPacer(args.real_time) if args.real_time is not None else None
    live = _live_view(args.live)
    record = _record_patterns(args.record)
    with open_system(args.system) as system:
        replacements = options.replacements(args.replace, Path(args.fmu_dir))
        parameters = options.pairs(args.set, "--set")
        if getattr(args, "parameters", None):
            from .nominal_parameters import nominal_overrides
            nominal, notices = nominal_overrides(Path(args.parameters), system, replacements)
            for notice in notices:
                print(f"subjugator run: notice: {notice}", file=sys.stderr)
            parameters = {**nominal, **parameters}
        simulation = CoSimulation(system, algorithm=algorithm, step_size=args.step,
                                  stop_time=args.stop_time, parameters=parameters, replacements=replacements,
                                  bounds=options.bounds(args.bound, args.bounds),
                                  strict_bindings=args.strict_bindings,
                                  observers=[o for o in (pacer, live) if o is not None],
                                  library=project_fmus())
        every = interval_steps(args.output_interval, simulation.step_size)
        if figures is not None:
            figures.watch(simulation)
        if progress.wanted(args.progress):
            simulation.observers.append(progress.RunBar(f"run {Path(args.system).name}", simulation.step_size))
        try:
            execution = simulation.prepare()          # a refusal leaves nothing loaded
        except ReplacementError as error:
            if args.check and error.details:
                print("\n".join(error.details))
            if error.details and not args.check:
                raise ReplacementError(f"{error} (every problem: the same command with --check)",
                                       error.details) from None
            raise
        variables = {name: unit.variables for name, unit in simulation.units.items()}
        try:
            selected = select_columns(["time", *simulation.output_signals()], record)
            if args.format == MCAP:
                from subjugator.ros2.bag import check_topics
                signals = ["time", *simulation.output_signals()]
                check_topics([signals[i] for i in selected], "--format mcap: the recorded signals")
            if args.check:
                print(f"the run can start: {len(simulation.units)} components, {simulation.stop_time:g} s "
                      f"at {simulation.step_size:g} s")
                simulation.release()
                return 0
            bindings = [b for m in execution.manipulators if isinstance(m, ParameterOverrides) for b in m.bindings]
            provenance = run_provenance(Path(args.system), variables, bindings, parameters, replacements,
                                        simulation.stop_time, simulation.step_size)
            out.mkdir(parents=True, exist_ok=True)
            clear_run_outputs(out)
        except Exception:                          # refused (or the folder cannot be written): nothing ran
            simulation.release()
            raise
        result = simulation.run(execution)
    if result.ok and figures is not None:
        figures.draw(result)                       # drawn while the files below are written
    for notice in result.notices:
        print(f"subjugator run: notice: {notice}", file=sys.stderr)
    series = out / f"timeseries{FORMATS[DEFAULT_FORMAT if args.format == MCAP else args.format]}"
    metrics = run_metrics(result, command, algorithm.name, bound, args.reversal_threshold)
    metrics["provenance"] = provenance
    if pacer is not None:
        metrics.update(pacer.summary())
    if live is not None:
        metrics["live_publications"] = live.published
        metrics["live_busy_s"] = live.busy_s
    rows = 0
    if len(result.data):
        rows = write_timeseries(result, series, every=every, record=record,
                                signals=signal_descriptions(variables, result.columns),
                                metadata={"command": command, "algorithm": algorithm.name,
                                          "output_interval_s": every * simulation.step_size,
                                          "provenance": provenance})
        if args.format == MCAP:
            from subjugator.ros2.bag import write_bag
            counts = write_bag(result, out / BAG_FOLDER, every=every, record=tuple(record))
            print(f"{out / BAG_FOLDER}: {sum(counts.values())} ROS 2 messages on {len(counts)} topics",
                  file=sys.stderr)
    write_json(metrics, out / "metrics.json")
    report_fmu_messages(result.messages, out / "fmu_log.txt")
    if result.ok and figures is not None:
        try:
            figures.finish()
        except FigureError as error:              # the run's files are written: exit 1, one line
            print(f"subjugator run: failed: {error}; the run's files are in {out} "
                  f"(subjugator plot {out} draws the figures from them)", file=sys.stderr)
            return 1
    if not result.ok:
        kept = ""
        if rows:
            interval = "every step" if every == 1 else f"one row every {every * simulation.step_size:g} s and the last"
            kept = f"; {result.steps} steps run, {rows} rows kept in {series} ({interval})"
        if "error_details" in metrics:
            kept += f" (every problem in {out / 'metrics.json'})"
        print(f"subjugator run: failed: {metrics['error']}{kept}", file=sys.stderr)
        # docs/errors.md: 2 refused (a configuration error found once running), 1 the run failed.
        return (130 if isinstance(result.error, KeyboardInterrupt) else
                2 if isinstance(result.error, ConfigurationError) else 1)
    if metrics["status"] == "tracking_lost":      # docs/errors.md: exit 4
        print(f"subjugator run: {metrics['tracking_lost']}", file=sys.stderr)
        return 4
    print(f"{out / 'metrics.json'}: {summary(metrics)}")
    return 0


def summary(metrics: dict) -> str:
    """The line a successful run ends with: the combined settling time (position and
    velocity, the paper's "reaches the desired path"), the final true position error and,
    with an estimator, the estimate's; then the wall time."""
    parts = []
    if "settling_time_combined_s" in metrics:
        settled = metrics["settling_time_combined_s"]
        parts.append(f"settled in {settled:g} s (position and velocity)" if settled is not None
                     else "not settled (position and velocity)")
    elif "settling_time_s" in metrics:
        settled = metrics["settling_time_s"]
        parts.append(f"settled in {settled:g} s (position)" if settled is not None else "not settled (position)")
    if metrics.get("final_position_error_m") is not None:
        error = f"final position error {metrics['final_position_error_m']:.3g} m (true)"
        if metrics.get("final_estimated_position_error_m") is not None:
            error += f", {metrics['final_estimated_position_error_m']:.3g} m (EKF estimate)"
        parts.append(error)
    parts.append(f"wall {metrics['wall_time_s']:.2f} s for {metrics['steps']} steps")
    return "; ".join(parts)


def list_parameters(args: argparse.Namespace) -> int:
    """Every parameter --set can set in this system (with its --replace FMUs), or with
    --list-signals every output it records: name, type, value (a parameter's: the system
    file's binding, else the FMU's start), unit and meaning, tab-separated."""
    with open_system(args.system) as system:
        simulation = CoSimulation(system, step_size=args.step, stop_time=args.stop_time,
                                  replacements=options.replacements(args.replace, Path(args.fmu_dir)), library=project_fmus())
        simulation.prepare()
        try:
            variables = {name: unit.variables for name, unit in simulation.units.items()}
            if args.list_signals:
                print("name\ttype\tunit\tdescription")
                for signal in simulation.output_signals():
                    component, _, name = signal.partition(".")
                    variable = variables[component][name]
                    print(f"{signal}\t{variable.type}\t{variable.unit or '-'}\t{variable.description}")
                return 0
            bound = {(c.name, name): value for c in system.components for name, (_, value) in c.parameters.items()}
            print("name\ttype\tvalue\tunit\tdescription")
            for component, names in settable_names(variables, system.connections).items():
                for name in names:
                    variable = variables[component][name]
                    value = bound.get((component, name), variable.start)
                    print(f"{component}.{name}\t{variable.type}\t{'-' if value is None else value}\t"
                          f"{variable.unit or '-'}\t{variable.description}")
        finally:
            simulation.release()
    return 0


def _live_view(address: str | None):
    """--live HOST:PORT: the Foxglove view (orchestration/ros2/live.py), or None."""
    if address is None:
        return None
    from subjugator.ros2.live import LiveView
    return LiveView(address)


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
    """The default run and its sign-function twin, each in its own process: the folder
    holds the first run's files, chattering.json and the twin's folder."""
    import subprocess
    out = Path(args.out)
    twin = out / SIGN_FUNCTION_FOLDER
    check_output_folder(out, force=args.force, also=PAPER_OUTPUTS)
    check_output_folder(twin, force=args.force)
    clear_run_outputs(out, also=PAPER_OUTPUTS)
    common = (["--stop-time", repr(args.stop_time)] if args.stop_time is not None else []) + \
        (["--progress"] if args.progress else []) + ["--tracking-bound", repr(args.tracking_bound), "--force"]
    runs = [(out, ["--no-plots"] if args.no_plots else []),
            (twin, ["--no-plots"] + [x for s in SIGN_FUNCTION for x in ("--set", s)])]
    for target, extra in runs:
        code = subprocess.call(subjugator_command("run", "--out", str(target), *common, *extra))
        if code:
            return code
    smooth = json.loads((out / "metrics.json").read_text())
    sign = json.loads((twin / "metrics.json").read_text())
    ratio = smooth["thrust_total_variation_N_per_s"] / sign["thrust_total_variation_N_per_s"]
    write_json({"command": "subjugator paper --out " + str(args.out),
                "thrust_total_variation_boundary_layer_N_per_s": smooth["thrust_total_variation_N_per_s"],
                "thrust_total_variation_sign_function_N_per_s": sign["thrust_total_variation_N_per_s"],
                "ratio": ratio}, out / "chattering.json")
    print(f"boundary layer / sign function total variation of thrust: {ratio:.4f}")
    return 0


def _add_output_options(parser: argparse.ArgumentParser, command: str) -> None:
    """--out and --force, as run and paper take them."""
    parser.add_argument("--out", default=options.default_out(command), metavar="DIR",
                        help="output folder, created if missing; the files of an earlier run there are "
                             "replaced, and a folder holding other files is refused")
    parser.add_argument("--force", action="store_true",
                        help="write into a folder that holds other files too (they are kept)")
    parser.add_argument("--tracking-bound", type=float, default=TRACKING_BOUND_M, metavar="METRES",
                        help="a run is ok only if the vehicle settled (true position error below 0.5 m) and "
                             "its error stayed below this bound from then to the end; else status "
                             "tracking_lost, exit 4, whatever the stop time (inf: not checked)")


def register(commands) -> None:
    run = commands.add_parser("run", help="run a system (default: the paper's scenario)",
                              epilog="examples:\n"
                                     "  subjugator run --set plant.hydro_scale=0.6 --out out/scale06\n"
                                     "  subjugator run --replace controller=pd --record plant.*,guidance.*_d "
                                     "--format csv --out out/pd\n"
                                     "  subjugator run --bound plant.pitch=1.4 --stop-time 60\n"
                                     "  subjugator run --replace controller=pd --list-parameters")
    options.add_system_options(run)
    run.add_argument("--parameters", metavar="FILE.ssv",
                     help="the controller's and estimator's nominal vehicle model from an SSP parameter "
                          "values file (subjugator identify writes one); --set wins over it")
    run.add_argument("--list-parameters", action="store_true",
                     help="list every parameter --set can set (with its type, value, unit and meaning) "
                          "and exit")
    run.add_argument("--list-signals", action="store_true",
                     help="list every signal the run records (for --bound and --record) and exit")
    run.add_argument("--check", action="store_true",
                     help="make every check a run makes before its first step, and exit (a replacement "
                          "that does not fit: every problem, one a line)")
    run.add_argument("--bound", action="append", default=[], metavar="COMPONENT.OUTPUT=LIMIT",
                     help="stop the run when |signal| exceeds LIMIT (SI units), e.g. plant.pitch=1.4 "
                          "(repeatable; non-finite values always stop it)")
    run.add_argument("--bounds", action="append", default=[], metavar="FILE",
                     help='JSON file of bounds, {"plant.pitch": 1.4, ...}; --bound overrides it')
    run.add_argument("--strict-bindings", action="store_true",
                     help="refuse a system-file parameter binding that a replacement FMU has no parameter for "
                          "(without it: dropped with a notice)")
    _add_output_options(run, "run")
    run.add_argument("--format", choices=RUN_FORMATS, default=DEFAULT_FORMAT,
                     help="time series file: parquet (compact, with each column's unit and meaning; "
                          "pandas.read_parquet, MATLAB parquetread), csv (17 significant digits), or mcap: "
                          f"the Parquet file and a rosbag2 folder {BAG_FOLDER}/ of ROS 2 messages in MCAP "
                          "(ENU/FLU frames; ros2 bag, Foxglove; docs/ros2.md)")
    run.add_argument("--output-interval", type=float, default=None, metavar="SECONDS",
                     help="write one row every SECONDS, a multiple of the step (0: every step; the metrics "
                          f"use every step whatever it is); default: about {DEFAULT_OUTPUT_INTERVAL_S:g} s "
                          "(the nearest whole number of steps)")
    run.add_argument("--record", action="append", default=[], metavar="SIGNALS",
                     help="write only these signals: comma-separated component.output names, wildcards "
                          "allowed (plant.*,guidance.x_d); default: every output (metrics use them all)")
    run.add_argument("--progress", action="store_true", help="show the progress bar even when stderr is not a terminal")
    plots = run.add_mutually_exclusive_group()
    plots.add_argument("--no-plots", action="store_true", help="skip the figures")
    plots.add_argument("--plots", metavar="NAMES", default=None,
                       help="draw only these figures, comma-separated: "
                            f"{', '.join(figure_name(f) for f in FIGURE_FILES)} (default: all)")
    run.add_argument("--reversal-threshold", type=float, default=REVERSAL_THRESHOLD_N, metavar="N",
                     help="a motor force change larger than this within one step counts as a reversal "
                          "in metrics.json")
    run.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None, metavar="FACTOR",
                     help="pace steps to the wall clock: 1 = real time, 2 = twice as fast (the option alone: 1; "
                          "default: not paced)")
    run.add_argument("--live", nargs="?", const="127.0.0.1:8765", default=None, metavar="HOST:PORT",
                     help="stream the run to Foxglove over WebSocket while it runs (the option alone: "
                          "127.0.0.1:8765), at most 10 publications a second of wall time (docs/ros2.md)")
    run.set_defaults(handler=command_run)

    paper = commands.add_parser("paper", help="the paper's results: default run and sign-function run",
                                epilog="example: subjugator paper --stop-time 60 --out out/paper60")
    _add_output_options(paper, "paper")
    paper.add_argument("--stop-time", type=float, default=None, metavar="SECONDS",
                       help="end of both runs, s; default: the paper's 300 s")
    paper.add_argument("--no-plots", action="store_true", help="skip the figures")
    paper.add_argument("--progress", action="store_true", help="progress bars even when stderr is not a terminal")
    paper.set_defaults(handler=command_paper)

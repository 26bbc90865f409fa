"""``subjugator run`` and ``subjugator paper``: one system run, and the paper's results."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from orchestration.engine.cosimulation import CoSimulation
from orchestration.engine.pacing import WallClockPacer
from orchestration.engine.result import RunResult
from orchestration.errors import ConfigurationError
from orchestration.process import subjugator_command
from orchestration.reports.files import write_json, write_timeseries
from orchestration.reports.metrics import REVERSAL_THRESHOLD_N, compute_metrics
from orchestration.ssp import read_ssd

from . import options

DEFAULT_OUT = Path("out")
#: Setting every boundary layer to zero gives the sign function of eq 21.
SIGN_FUNCTION = [f"controller.phi_{d}=0" for d in "uvwpqr"]


def command_run(args: argparse.Namespace) -> int:
    command = options.invocation()
    out = Path(args.out)
    algorithm = args.algorithm or "gauss-seidel"
    pacer = WallClockPacer(args.real_time) if args.real_time is not None else None
    simulation = CoSimulation(read_ssd(args.system), algorithm=algorithm, step_size=args.step,
                              stop_time=args.stop_time, parameters=options.pairs(args.set, "--set"),
                              replacements=options.replacements(args.replace, Path(args.fmu_dir)),
                              bounds=options.bounds(args.bound, args.bounds),
                              observers=[pacer] if pacer else [])
    result = simulation.run()
    out.mkdir(parents=True, exist_ok=True)
    if len(result.data):
        write_timeseries(result, out / "timeseries.csv")
    metrics = run_metrics(result, command, algorithm, args.reversal_threshold)
    if pacer is not None:
        metrics.update(pacer.summary())
    write_json(metrics, out / "metrics.json")
    report_fmu_messages(result.messages, out / "fmu_log.txt")
    if result.ok and not args.no_plots:
        from orchestration.reports.plots import write_figures   # matplotlib: 1-2 s to import, only when plotting
        write_figures(result, out, command)
    if not result.ok:
        kept = f"; {result.steps} steps kept in {out / 'timeseries.csv'}" if len(result.data) else ""
        print(f"subjugator run: failed: {metrics['error']}{kept}", file=sys.stderr)
        # docs/errors.md: 2 refused before running (system file, --set, --bound), 1 the run failed.
        return (130 if isinstance(result.error, KeyboardInterrupt) else
                2 if isinstance(result.error, ConfigurationError) else 1)
    print(f"{out / 'metrics.json'}: settling {metrics.get('settling_time_s')} s, "
          f"wall {metrics['wall_time_s']:.2f} s for {metrics['steps']} steps")
    return 0


def run_metrics(result: RunResult, command: str, algorithm: str,
                reversal_threshold: float = REVERSAL_THRESHOLD_N) -> dict:
    """metrics.json of a run, failed or not, with how it ended."""
    metrics = (compute_metrics(result, reversal_threshold) if len(result.data)
               else {"status": "failed", "error": str(result.error)})
    metrics["command"] = command
    metrics["algorithm"] = algorithm
    metrics["order"] = result.order
    metrics["status"] = ("ok" if result.ok else
                         "interrupted" if isinstance(result.error, KeyboardInterrupt) else "failed")
    if not result.ok:
        metrics["error"] = str(result.error) or type(result.error).__name__
    metrics["fmus_released"] = result.released
    return metrics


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
    runs = [("", []), ("sign_function", ["--no-plots"] + [x for s in SIGN_FUNCTION for x in ("--set", s)])]
    for sub, extra in runs:
        target = out / sub if sub else out
        code = subprocess.call(subjugator_command("run", "--out", str(target), *extra))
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
                              formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    options.add_system_options(run)
    run.add_argument("--bound", action="append", default=[], metavar="COMPONENT.OUTPUT=LIMIT",
                     help="stop the run when |signal| exceeds LIMIT (SI units), e.g. plant.pitch=1.4 "
                          "(repeatable; non-finite values always stop it)")
    run.add_argument("--bounds", action="append", default=[], metavar="FILE",
                     help='JSON file of bounds, {"plant.pitch": 1.4, ...}; --bound overrides it')
    run.add_argument("--out", default=str(DEFAULT_OUT), help="output directory")
    run.add_argument("--no-plots", action="store_true", help="skip the figures")
    run.add_argument("--reversal-threshold", type=float, default=REVERSAL_THRESHOLD_N, metavar="N",
                     help="a motor force change larger than this within one step counts as a reversal "
                          "in metrics.json")
    run.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None, metavar="FACTOR",
                     help="pace steps to the wall clock: 1 (the default) = real time, 2 = twice as fast")
    run.set_defaults(handler=command_run)

    paper = commands.add_parser("paper", help="the paper's results: default run and sign-function run",
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    paper.add_argument("--out", default="results/paper", help="output directory")
    paper.set_defaults(handler=command_paper)

"""The ``subjugator`` command line.

``subjugator run`` with no options runs the paper's scenario (Figure 3:
guidance, sliding-mode controller, plant, EKF; 300 s at 10 ms) and writes
timeseries.csv, metrics.json and the figures.  Every failure is one line
on stderr and a non-zero exit; what was computed before it is kept.
"""
from __future__ import annotations

import argparse
import importlib
import shlex
import subprocess
import sys
from pathlib import Path

from .build import DEFAULT_DESTINATION, build_all
from .master import ALGORITHMS, CoSimulation
from .metrics import compute_metrics
from .plots import write_figures
from .realtime import attach_pacer
from .results import write_json, write_timeseries
from .ssp import SystemFileError, read_ssd
from .systems import PAPER_SYSTEM, write_system_files

DEFAULT_OUT = Path("out")
#: Modules of orchestration/ that add sub-commands through register(commands).
COMMAND_MODULES: tuple[str, ...] = ("interface_doc", "hil_server")
#: Setting every boundary layer to zero gives the sign function of eq 21.
SIGN_FUNCTION = [f"controller.phi_{d}=0" for d in "uvwpqr"]


def _pairs(items: list[str], option: str) -> dict[str, str]:
    pairs = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key or not value:
            raise SystemFileError(f"{option} {item!r}: expected NAME=VALUE")
        pairs[key.strip()] = value.strip()
    return pairs


def command_build(args: argparse.Namespace) -> int:
    for path in build_all(Path(args.out)):
        print(path)
    return 0


def command_systems(args: argparse.Namespace) -> int:
    for path in write_system_files():
        print(path)
    return 0


def command_run(args: argparse.Namespace) -> int:
    command = "subjugator " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    out = Path(args.out)
    system = read_ssd(args.system)
    simulation = CoSimulation(system, algorithm=args.algorithm, step_size=args.step,
                              stop_time=args.stop_time, parameters=_pairs(args.set, "--set"),
                              replacements={k: Path(v) for k, v in _pairs(args.replace, "--replace").items()})
    pacer = attach_pacer(simulation, args.real_time)
    result = simulation.run()
    out.mkdir(parents=True, exist_ok=True)
    if len(result.data):
        write_timeseries(result, out / "timeseries.csv")
    metrics = compute_metrics(result) if len(result.data) else {"status": "failed", "error": str(result.error)}
    metrics["command"] = command
    metrics["algorithm"] = args.algorithm
    metrics["order"] = result.order
    if pacer is not None:
        metrics.update(pacer.summary())
    write_json(metrics, out / "metrics.json")
    if result.ok and not args.no_plots:
        write_figures(result, out, command)
    if not result.ok:
        kept = f"; {result.steps} steps kept in {out / 'timeseries.csv'}" if len(result.data) else ""
        print(f"subjugator run: failed: {result.error}{kept}", file=sys.stderr)
        return 130 if isinstance(result.error, KeyboardInterrupt) else 1
    print(f"{out / 'metrics.json'}: settling {metrics.get('settling_time_s')} s, "
          f"wall {metrics['wall_time_s']:.2f} s for {metrics['steps']} steps")
    return 0


def command_paper(args: argparse.Namespace) -> int:
    """The default run and its sign-function twin, each in its own process."""
    out = Path(args.out)
    runs = [("", []), ("sign_function", ["--no-plots"] + [x for s in SIGN_FUNCTION for x in ("--set", s)])]
    for sub, extra in runs:
        target = out / sub if sub else out
        cmd = [sys.executable, "-m", "orchestration.cli", "run", "--out", str(target)] + extra
        code = subprocess.call(cmd)
        if code:
            return code
    import json
    smooth = json.loads((out / "metrics.json").read_text())
    sign = json.loads((out / "sign_function" / "metrics.json").read_text())
    ratio = smooth["thrust_total_variation_N_per_s"] / sign["thrust_total_variation_N_per_s"]
    write_json({"command": "subjugator paper --out " + str(args.out),
                "thrust_total_variation_boundary_layer_N_per_s": smooth["thrust_total_variation_N_per_s"],
                "thrust_total_variation_sign_function_N_per_s": sign["thrust_total_variation_N_per_s"],
                "ratio": ratio}, out / "chattering.json")
    print(f"boundary layer / sign function total variation of thrust: {ratio:.4f}")
    return 0


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="subjugator", description=__doc__.split("\n\n")[0])
    commands = top.add_subparsers(dest="command", required=True)

    build = commands.add_parser("build", help="build the FMUs with pythonfmu")
    build.add_argument("--out", default=str(DEFAULT_DESTINATION), help="directory for the .fmu files")
    build.set_defaults(handler=command_build)

    systems = commands.add_parser("systems", help="regenerate systems/*.ssd from the FMU declarations")
    systems.set_defaults(handler=command_systems)

    run = commands.add_parser("run", help="run a system (default: the paper's scenario)")
    run.add_argument("--system", default=str(PAPER_SYSTEM), help="SSP system structure file (.ssd)")
    run.add_argument("--stop-time", type=float, default=None, help="s; default: the system's")
    run.add_argument("--step", type=float, default=None, help="communication step, s; default: the system's")
    run.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                     help="set a parameter, e.g. plant.hydro_scale=0.6 (repeatable)")
    run.add_argument("--replace", action="append", default=[], metavar="COMPONENT=FMU",
                     help="use another FMU for a component, e.g. controller=my.fmu (repeatable)")
    run.add_argument("--algorithm", choices=ALGORITHMS, default="gauss-seidel")
    run.add_argument("--out", default=str(DEFAULT_OUT), help="output directory")
    run.add_argument("--no-plots", action="store_true", help="skip the figures")
    run.add_argument("--real-time", type=float, nargs="?", const=1.0, default=None, metavar="FACTOR",
                     help="pace steps to the wall clock: 1 (the default) = real time, 2 = twice as fast")
    run.set_defaults(handler=command_run)

    paper = commands.add_parser("paper", help="the paper's results: default run and sign-function run")
    paper.add_argument("--out", default="results/paper")
    paper.set_defaults(handler=command_paper)

    # Further commands live in their own modules, each with register(commands).
    for module in COMMAND_MODULES:
        importlib.import_module(f"orchestration.{module}").register(commands)
    return top


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.handler(args)
    except (SystemFileError, ValueError, OSError) as error:
        print(f"subjugator {args.command}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"subjugator {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())

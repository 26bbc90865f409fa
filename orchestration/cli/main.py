"""The ``subjugator`` command line.

``subjugator run`` with no options runs the paper's scenario (Figure 3:
guidance, sliding-mode controller, plant, EKF; 300 s at 10 ms) and writes
timeseries.csv, metrics.json and the figures.  Every failure is one line
on stderr and a non-zero exit; what was computed before it is kept.
"""
from __future__ import annotations

import argparse
import importlib
import os
import shlex
import subprocess
import sys
import warnings
from pathlib import Path

from orchestration.build.fmus import DEFAULT_DESTINATION, build_all
from orchestration.build.kernels import KernelCompileError
from orchestration.engine.cosimulation import ALGORITHMS, CoSimulation
from orchestration.reports.metrics import compute_metrics
from orchestration.engine.pacing import attach_pacer
from orchestration.reports.files import write_json, write_timeseries
from orchestration.ssp.structure import SystemFileError, read_ssd
from orchestration.paths import PAPER_SYSTEM
from orchestration.ssp.project_systems import write_system_files

DEFAULT_OUT = Path("out")
#: Modules of orchestration/ that add sub-commands through register(commands).
COMMAND_MODULES: tuple[str, ...] = ("reports.interfaces", "external.hil_board", "studies.sweep", "external.libcosim",
                                    "ssp.package")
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


def _bounds(items: list[str], files: list[str]) -> dict[str, float]:
    """--bounds FILE (a JSON object {"plant.pitch": 1.4, ...}) then --bound NAME=VALUE, SI units."""
    import json
    raw: dict[str, object] = {}
    for name in files:
        try:
            loaded = json.loads(Path(name).read_text(encoding="utf-8"))
        except (OSError, ValueError) as error:
            raise SystemFileError(f"--bounds {name}: cannot be read as JSON ({error})") from None
        if not isinstance(loaded, dict):
            raise SystemFileError(f"--bounds {name}: expected a JSON object of signal: bound")
        raw.update(loaded)
    raw.update(_pairs(items, "--bound"))
    bounds = {}
    for key, value in raw.items():
        try:
            bounds[key] = float(value)
        except (TypeError, ValueError):
            raise SystemFileError(f"--bound {key}={value!r}: not a number") from None
    return bounds


def command_build(args: argparse.Namespace) -> int:
    try:
        paths = build_all(Path(args.out), compile_kernels=False if args.no_compile else None)
    except KernelCompileError as error:      # Pythran's own lines, as they are: they say where
        print(f"subjugator build: {error}", file=sys.stderr)
        return 1
    for path in paths:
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
                              replacements={k: Path(v) for k, v in _pairs(args.replace, "--replace").items()},
                              bounds=_bounds(args.bound, args.bounds))
    pacer = attach_pacer(simulation, args.real_time)
    result = simulation.run()
    out.mkdir(parents=True, exist_ok=True)
    if len(result.data):
        write_timeseries(result, out / "timeseries.csv")
    metrics = compute_metrics(result) if len(result.data) else {"status": "failed", "error": str(result.error)}
    metrics["command"] = command
    metrics["algorithm"] = args.algorithm
    metrics["order"] = result.order
    metrics["status"] = ("ok" if result.ok else
                         "interrupted" if isinstance(result.error, KeyboardInterrupt) else "failed")
    if not result.ok:
        metrics["error"] = str(result.error) or type(result.error).__name__
    metrics["fmus_released"] = result.released
    if pacer is not None:
        metrics.update(pacer.summary())
    write_json(metrics, out / "metrics.json")
    _report_fmu_messages(result.messages, out / "fmu_log.txt")
    if result.ok and not args.no_plots:
        from orchestration.reports.plots import write_figures   # matplotlib: 1-2 s to import, only when plotting
        write_figures(result, out, command)
    if not result.ok:
        kept = f"; {result.steps} steps kept in {out / 'timeseries.csv'}" if len(result.data) else ""
        print(f"subjugator run: failed: {metrics['error']}{kept}", file=sys.stderr)
        # docs/errors.md: 2 refused before running (system file, --set, --bound), 1 the run failed.
        return (130 if isinstance(result.error, KeyboardInterrupt) else
                2 if isinstance(result.error, SystemFileError) else 1)
    print(f"{out / 'metrics.json'}: settling {metrics.get('settling_time_s')} s, "
          f"wall {metrics['wall_time_s']:.2f} s for {metrics['steps']} steps")
    return 0


def _report_fmu_messages(messages: dict[str, list], path: Path) -> None:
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
    build.add_argument("--no-compile", action="store_true",
                       help="ship the kernels as Python only (no Pythran, no C++ compiler needed; "
                            "slower FMUs); the same as SUBJUGATOR_KERNELS=python")
    build.set_defaults(handler=command_build)

    systems = commands.add_parser("systems", help="regenerate systems/*.ssd from the FMU declarations")
    systems.set_defaults(handler=command_systems)

    run = commands.add_parser("run", help="run a system (default: the paper's scenario)")
    run.add_argument("--system", default=str(PAPER_SYSTEM), help="SSP system structure file (.ssd)")
    run.add_argument("--stop-time", type=float, default=None, help="s; default: the system's")
    run.add_argument("--step", type=float, default=None, help="communication step, s; default: the system's")
    run.add_argument("--set", action="append", default=[], metavar="COMPONENT.VARIABLE=VALUE",
                     help="set a parameter, e.g. plant.hydro_scale=0.6 (repeatable)")
    run.add_argument("--bound", action="append", default=[], metavar="COMPONENT.OUTPUT=LIMIT",
                     help="stop the run when |signal| exceeds LIMIT (SI units), e.g. plant.pitch=1.4 "
                          "(repeatable; non-finite values always stop it)")
    run.add_argument("--bounds", action="append", default=[], metavar="FILE",
                     help='JSON file of bounds, {"plant.pitch": 1.4, ...}; --bound overrides it')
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
    # Numeric overflow inside an FMU (numpy RuntimeWarning) surfaces as a
    # non-finite signal, which the master reports in one line; the warning's
    # source listing would only clutter stderr.
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    args = parser().parse_args(argv)
    try:
        return args.handler(args)
    except (SystemFileError, ValueError, OSError) as error:
        print(f"subjugator {args.command}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"subjugator {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as error:   # a bug: still one line, never a traceback (issue 7)
        text = " ".join(str(error).split())
        print(f"subjugator {args.command}: internal error: {type(error).__name__}: {text}", file=sys.stderr)
        return 3


def entry() -> None:
    """The console script: ``main``, then leave without unloading the FMUs.

    pythonfmu 0.7.0 corrupts memory while finalising its embedded
    interpreter at process exit (valgrind: invalid read in
    finalizePythonInterpreter), which now and then aborts a run that has
    already written all its results.  Every result is on disk by now, so
    the process ends with os._exit after flushing its streams.
    """
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    entry()

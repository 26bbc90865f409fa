"""The ``subjugator`` command line.

``subjugator run`` with no options runs the paper's scenario (Figure 3:
guidance, sliding-mode controller, plant, EKF; 300 s at 10 ms) and writes
timeseries.csv, metrics.json and the figures.  Every failure is one line
on stderr and a non-zero exit; what was computed before it is kept.
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings

from subjugator.errors import ConfigurationError

from . import build, doctor, export, hil, identify, libcosim, options, reports, ros2, run, ssp, study, sweep

#: The modules that add sub-commands, each through register(commands), in help order.
COMMAND_MODULES = (build, run, sweep, study, reports, identify, export, libcosim, ssp, hil, ros2, doctor)
#: The commands that run the project's FMUs or system files (an installed toolkit builds them first).
NEEDS_FMUS = ("run", "paper", "sweep", "study", "libcosim", "ssp-package", "ssp-tools", "systems")
#: The commands whose main thread only waits for its run processes: SIGTERM (a batch
#: system's cancel, `kill`) ends them as Ctrl-C does, the run processes killed and the runs
#: done kept, where Python's default would leave the run processes running their runs.
TERMINATED_AS_INTERRUPTED = ("sweep", "study")


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def parser() -> argparse.ArgumentParser:
    top = argparse.ArgumentParser(prog="subjugator", description=__doc__.split("\n\n")[0],
                                  epilog="examples:\n  subjugator run --out out/paper\n"
                                         "  subjugator run --set plant.hydro_scale=0.6 --replace controller=pd --out out/pd06\n"
                                         "  subjugator compare out/paper out/pd06\n"
                                         "  subjugator sweep --grid plant.hydro_scale=0.5,1,2 --grid controller=smc,pd "
                                         "--out out/sweep\n"
                                         "  subjugator study --list\n"
                                         "`subjugator COMMAND --help` lists each command's options, units and defaults.",
                                  formatter_class=options.HelpFormatter)
    top.add_argument("--version", action=_VersionAction)
    commands = top.add_subparsers(dest="command", required=True, parser_class=options.CommandParser)
    for module in COMMAND_MODULES:
        module.register(commands)
    return top


class _VersionAction(argparse.Action):
    """--version, the installed version looked up only when asked: importlib.metadata
    would otherwise cost every command some 30 ms of start-up."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, **kwargs) -> None:
        super().__init__(option_strings, dest=dest, default=argparse.SUPPRESS, nargs=0,
                         help="show program's version number and exit")

    def __call__(self, parser, namespace, values, option_string=None) -> None:
        print(f"{parser.prog} {_version()}")
        parser.exit()


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("subjugator-fmi")
    except PackageNotFoundError:
        return "(not installed)"


def main(argv: list[str] | None = None) -> int:
    # Numeric overflow inside an FMU (numpy RuntimeWarning) surfaces as a
    # non-finite signal, which the master reports in one line; the warning's
    # source listing would only clutter stderr.
    warnings.filterwarnings("ignore", category=RuntimeWarning)
    args = parser().parse_args(argv)
    if args.command in TERMINATED_AS_INTERRUPTED:
        signal.signal(signal.SIGTERM, _interrupt)
    try:
        if args.command in NEEDS_FMUS:
            from subjugator.build.first_use import ensure_built
            ensure_built()
        return args.handler(args)
    except (ConfigurationError, OSError) as error:   # docs/errors.md: 2, refused before running
        print(f"subjugator {args.command}: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"subjugator {args.command}: interrupted", file=sys.stderr)
        return 130
    except Exception as error:   # a bug: still one line, never a traceback (docs/errors.md)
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

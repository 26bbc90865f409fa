"""``subjugator identify RUN... --out DIR``: the vehicle's parameters from recorded runs.

Reads only what a real vehicle logs (commanded motor forces, gyro, tilt, compass, depth,
DVL; orchestration/identification/records.py) and writes identified.ssv (the estimates
with their 1-sigma as annotations) and report.md with its figures.  A run that does not
excite a degree of freedom is refused by name (exit 2, as every refusal), and then no .ssv
is written.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import options


def command_identify(args: argparse.Namespace) -> int:
    from subjugator.identification.identify import IdentificationRefused, identify, parse_fixes, write_parameters
    from subjugator.identification.records import read_record
    from subjugator.identification.report import write_report
    fixed = parse_fixes(args.fix)
    try:
        result = identify([Path(r) for r in args.runs], fixed, args.deadband, args.window, args.block, args.max_nfev)
    except IdentificationRefused as error:
        print(f"subjugator identify: refused: {error}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    held_out = [read_record(Path(r)) for r in args.holdout]
    write_parameters(result, out / "identified.ssv")
    report = write_report(result, held_out, out, options.invocation(), args.deadband)
    print(out / "identified.ssv")
    print(report)
    return 0


def register(commands) -> None:
    parser = commands.add_parser(
        "identify", help="the vehicle's added mass, drag, damping, trim and thruster lag from recorded runs",
        formatter_class=options.HelpFormatter,
        epilog="example: subjugator identify out/ex1 out/ex2 --holdout out/ex3 --out out/identified\n"
               "record the runs with --output-interval 0 (every step); fly excitation missions "
               "(fmus/guidance/excitation.py)")
    parser.add_argument("runs", nargs="+", help="run output folders to fit (timeseries.parquet or .csv)")
    parser.add_argument("--out", default="out/identified", help="where identified.ssv and report.md go")
    parser.add_argument("--holdout", action="append", default=[], metavar="RUN",
                        help="a run folder held out of the fit, for the prediction errors (repeatable)")
    parser.add_argument("--fix", action="append", default=[], metavar="NAME=VALUE",
                        help="hold a parameter at a value instead of fitting it (repeatable)")
    parser.add_argument("--deadband", type=float, default=0.0,
                        help="the thrusters' dead zone, N (held, not fitted)")
    parser.add_argument("--window", type=float, default=4.0, help="output-error window, s")
    parser.add_argument("--block", type=float, default=30.0, help="span of one constant current estimate, s")
    parser.add_argument("--max-nfev", type=int, default=40, help="evaluations per output-error pass")
    parser.set_defaults(handler=command_identify)

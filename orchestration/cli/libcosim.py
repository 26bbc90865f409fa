"""``subjugator libcosim``: a system file in OSP libcosim, optionally compared with our
own master."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from orchestration.paths import PAPER_SYSTEM


def command_libcosim(args: argparse.Namespace) -> int:
    from orchestration.external.libcosim import _exit_without_finalizing, compare_engines, run_libcosim
    from orchestration.reports.files import write_timeseries
    if args.compare:
        agreement = compare_engines(args.system, args.out, args.stop_time)
        print(f"{Path(args.out) / 'agreement.json'}: libcosim vs fmpy master (Jacobi), "
              f"{agreement['steps']} steps: largest difference {agreement['worst_max_abs_difference']:.3g} "
              f"({agreement['worst_signal']})")
        return 0
    result = run_libcosim(args.system, args.stop_time)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if len(result.data):
        write_timeseries(result, out / "timeseries.csv")
    if not result.ok:
        print(f"subjugator libcosim: failed: {result.error}", file=sys.stderr)
        _exit_without_finalizing(1)
    print(f"{out / 'timeseries.csv'}: {result.steps} steps in libcosim, wall {result.wall_time_s:.2f} s")
    _exit_without_finalizing(0)


def register(commands) -> None:
    parser = commands.add_parser("libcosim", help="run a system file in OSP libcosim (libcosimpy)",
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--system", default=str(PAPER_SYSTEM), help="system file (.ssd or .ssp)")
    parser.add_argument("--stop-time", type=float, default=None, help="s; default: the system's")
    parser.add_argument("--out", default="out/libcosim", help="directory for timeseries.csv")
    parser.add_argument("--compare", action="store_true",
                        help="also run `subjugator run --algorithm jacobi` and write agreement.json")
    parser.set_defaults(handler=command_libcosim)

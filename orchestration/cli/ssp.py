"""``subjugator ssp-package``: a system file and its FMUs as one .ssp archive."""
from __future__ import annotations

import argparse

from subjugator.paths import PAPER_SYSTEM


def command_ssp_package(args: argparse.Namespace) -> int:
    from subjugator.ssp.package import write_ssp_package
    print(write_ssp_package(args.system, args.out))
    return 0


def register(commands) -> None:
    parser = commands.add_parser("ssp-package", help="pack a system file and its FMUs into one .ssp archive",
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                 epilog="example: subjugator ssp-package --system systems/truth_feedback.ssd "
                                        "--out out/truth_feedback.ssp")
    parser.add_argument("--system", default=str(PAPER_SYSTEM), help="system structure file (.ssd)")
    parser.add_argument("--out", default="build/paper.ssp", help="the .ssp file to write")
    parser.set_defaults(handler=command_ssp_package)
    register_tools(commands)


def command_ssp_tools(args: argparse.Namespace) -> int:
    from pathlib import Path

    from subjugator.external.ssp_tools import compare_tools
    out = Path(args.out)
    package = out / "system.ssp"
    if Path(args.system).suffix.lower() == ".ssp":
        package = Path(args.system)
    else:
        from subjugator.ssp.package import write_ssp_package
        write_ssp_package(args.system, package)
    from . import progress
    with progress.StageBar("ssp-tools", ("jacobi", "ecos", "omsimulator"), args.progress) as bar:
        report = compare_tools(package.resolve(), out.resolve(), args.stop_time, args.tolerance, stage=bar.start)
    for name, outcome in report["tools"].items():
        print(f"{name}: {verdict_line(outcome)}")
    print(out / "agreement.json")
    return 0 if all(o["status"] in ("ok", "not installed") for o in report["tools"].values()) else 1


def verdict_line(outcome: dict) -> str:
    """One tool's verdict: ok or differs with the largest difference, its signal and time."""
    if outcome["status"] == "incomplete":
        return (f"incomplete, no verdict: {outcome['error']} (largest difference "
                f"{outcome['worst_max_abs_difference']:.3g} in {outcome['worst_signal']})")
    if outcome["status"] not in ("ok", "differs"):
        return f"{outcome['status']} {outcome.get('error', '')}".rstrip()
    return (f"{outcome['status']}: largest difference {outcome['worst_max_abs_difference']:.3g} "
            f"in {outcome['worst_signal']} at t = {outcome['worst_time_s']:.6g} s "
            f"(tolerance {outcome['tolerance']:.3g}; {outcome['outputs_compared']} outputs over "
            f"{outcome['points_compared']} points)")


def register_tools(commands) -> None:
    from subjugator.external.ssp_tools import DEFAULT_TOLERANCE
    parser = commands.add_parser("ssp-tools", help="run the system in Ecos's and OMSimulator's command lines "
                                                   "(where installed) and compare with our Jacobi run",
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                 epilog="example: subjugator ssp-tools --stop-time 20 --out out/ssp-tools; "
                                        "exits 1 when a tool's run differs from ours or fails")
    parser.add_argument("--system", default=str(PAPER_SYSTEM), help="system file (.ssd, packed first, or .ssp)")
    parser.add_argument("--stop-time", type=float, default=20.0, help="s")
    parser.add_argument("--tolerance", type=float, default=DEFAULT_TOLERANCE,
                        help="largest difference of any shared output (in its SI unit) that is still ok")
    parser.add_argument("--out", default="out/ssp-tools", help="output directory")
    parser.add_argument("--progress", action="store_true",
                        help="show the progress bar even when stderr is not a terminal")
    parser.set_defaults(handler=command_ssp_tools)

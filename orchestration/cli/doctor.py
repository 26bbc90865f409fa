"""``subjugator doctor``: which kernels are compiled, the FMUs' build state, the versions."""
from __future__ import annotations

import argparse


def command_doctor(args: argparse.Namespace) -> int:
    from subjugator.build.doctor import report
    lines, ok = report()
    print("\n".join(lines))
    return 0 if ok else 1


def register(commands) -> None:
    doctor = commands.add_parser("doctor", help="which kernels are compiled, the FMUs' build state, the versions",
                                 epilog="example: subjugator doctor (exit 1 when a kernel is not compiled or "
                                        "the FMUs run Python kernels)")
    doctor.set_defaults(handler=command_doctor)

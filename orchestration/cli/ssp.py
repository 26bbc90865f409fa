"""``subjugator ssp-package``: a system file and its FMUs as one .ssp archive."""
from __future__ import annotations

import argparse

from orchestration.paths import PAPER_SYSTEM


def command_ssp_package(args: argparse.Namespace) -> int:
    from orchestration.ssp.package import write_ssp_package
    print(write_ssp_package(args.system, args.out))
    return 0


def register(commands) -> None:
    parser = commands.add_parser("ssp-package", help="pack a system file and its FMUs into one .ssp archive",
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--system", default=str(PAPER_SYSTEM), help="system structure file (.ssd)")
    parser.add_argument("--out", default="build/paper.ssp", help="the .ssp file to write")
    parser.set_defaults(handler=command_ssp_package)

"""``subjugator build``, ``systems`` and ``interfaces``: the FMUs, the system files and
the interface contract, each generated from the FMU classes."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subjugator.paths import FMU3_DIRECTORY, FMU_DIRECTORY, INTERFACES_DOCUMENT


def command_build(args: argparse.Namespace) -> int:
    import tempfile

    from subjugator.build.fmi3_fmus import build_fmi3
    from subjugator.build.fmus import WRAPPER_DIRECTORY, build_all
    from subjugator.build.kernels import KernelCompileError
    with tempfile.TemporaryDirectory(prefix="subjugator_fmi2_") as scratch:
        # The FMI 3.0 FMUs are made from the FMI 2.0 ones: --fmi 3 builds those in scratch.
        fmi2_out = Path(scratch) if args.fmi == "3" else Path(args.out)
        try:
            paths = build_all(fmi2_out, compile_kernels=False if args.no_compile else None)
        except KernelCompileError as error:      # Pythran's own lines, as they are: they say where
            print(f"subjugator build: {error}", file=sys.stderr)
            return 1
        fmi3 = build_fmi3(paths, fmi3_directory(args), WRAPPER_DIRECTORY) if args.fmi != "2" else []
        for path in ([] if args.fmi == "3" else paths) + fmi3:
            print(path)
    return 0


def fmi3_directory(args: argparse.Namespace) -> Path:
    """--out3; without it, beside --out (``OUT`` and ``OUT3``, as build/fmus and
    build/fmus3), so that a build elsewhere never replaces the checkout's FMI 3.0 FMUs,
    which must stay the FMI 3.0 forms of build/fmus (the same GUIDs)."""
    if args.out3 is not None:
        return Path(args.out3)
    out = Path(args.out)
    return out.with_name(out.name + "3")


def command_systems(args: argparse.Namespace) -> int:
    from subjugator.systems import write_system_files
    for path in write_system_files():
        print(path)
    return 0


def command_interfaces(args: argparse.Namespace) -> int:
    from subjugator.reports.interfaces import write_document
    print(write_document(Path(args.out)))
    return 0


def register(commands) -> None:
    build = commands.add_parser("build", help="build the FMUs (FMI 2.0 and 3.0) with pythonfmu and our wrapper",
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                epilog="examples: subjugator build; subjugator build --fmi 2 --no-compile --out /tmp/fmus")
    build.add_argument("--out", default=str(FMU_DIRECTORY), help="directory for the FMI 2.0 .fmu files")
    build.add_argument("--out3", default=None,
                       help=f"directory for the FMI 3.0 .fmu files (default: {FMU3_DIRECTORY} with the default "
                            "--out, else OUT3 beside OUT)")
    build.add_argument("--fmi", choices=("2", "3", "both"), default="both",
                       help="which FMI version to build: the FMI 3.0 FMUs are made from the FMI 2.0 ones "
                            "(same model classes, same Python slave, the wrapper's FMI 3.0 entry points)")
    build.add_argument("--no-compile", action="store_true",
                       help="ship the kernels as Python only (no Pythran, no C++ compiler needed; "
                            "slower FMUs); the same as SUBJUGATOR_KERNELS=python")
    build.set_defaults(handler=command_build)

    systems = commands.add_parser("systems", help="regenerate systems/*.ssd from the FMU declarations",
                                  epilog="example: subjugator systems && git diff systems/")
    systems.set_defaults(handler=command_systems)

    interfaces = commands.add_parser("interfaces", help="write the interface contract docs/interfaces.md",
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                     epilog="example: subjugator interfaces --out /tmp/interfaces.md")
    interfaces.add_argument("--out", default=str(INTERFACES_DOCUMENT), help="Markdown file to write")
    interfaces.set_defaults(handler=command_interfaces)

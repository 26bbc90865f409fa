"""``subjugator libcosim``: a system file in OSP libcosim, optionally compared with our
own master."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from subjugator.engine.algorithms import Jacobi
from subjugator.errors import ConfigurationError

from . import options, progress


def _system_file(args: argparse.Namespace) -> Path:
    """The system file as given, or a variant of it (out/system.ssd) with --set, --replace, --step."""
    if not (args.set or args.replace or args.step is not None):
        return Path(args.system)
    from subjugator.ssp import write_ssd
    from subjugator.ssp.package import open_system
    from subjugator.ssp.variants import variant
    with open_system(args.system) as system:
        changed = variant(system, parameters=options.pairs(args.set, "--set"),
                          replacements=options.replacements(args.replace, Path(args.fmu_dir)), step_size=args.step)
    path = Path(args.out) / "system.ssd"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_ssd(changed, path)
    return path


def command_libcosim(args: argparse.Namespace) -> int:
    from subjugator.external.libcosim import _exit_without_finalizing, compare_engines, run_libcosim
    from subjugator.reports.files import write_timeseries
    if args.algorithm not in (None, Jacobi.name):
        raise ConfigurationError(f"--algorithm {args.algorithm}: libcosim's fixed-step algorithm is {Jacobi.name}")
    args.system = str(_system_file(args))
    if args.compare:
        print(f"subjugator libcosim: running {Path(args.system).name} in libcosim and in our master "
              f"(Jacobi), each in its own process ...", file=sys.stderr, flush=True)
        with progress.WaitBar("libcosim and our master", ("libcosim", "jacobi"), args.progress) as bar:
            agreement = compare_engines(args.system, args.out, args.stop_time, waiting=bar.update)
        print(f"{Path(args.out) / 'agreement.json'}: libcosim vs fmpy master (Jacobi), "
              f"{agreement['steps']} steps: largest difference {agreement['worst_max_abs_difference']:.3g} "
              f"({agreement['worst_signal']})")
        return 0
    print(f"subjugator libcosim: running {Path(args.system).name} in libcosim ...", file=sys.stderr, flush=True)
    with progress.StepBar(f"libcosim {Path(args.system).name}", args.progress) as bar:
        result = run_libcosim(args.system, args.stop_time, progress=bar.update)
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
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter,
                                 epilog="example: subjugator libcosim --set plant.hydro_scale=2 --compare "
                                        "--stop-time 20 --out out/libcosim_scale2")
    options.add_system_options(parser)
    parser.add_argument("--out", default="out/libcosim", help="directory for timeseries.csv (and system.ssd, "
                                                              "the variant file, with --set, --replace or --step)")
    parser.add_argument("--compare", action="store_true",
                        help="also run `subjugator run --algorithm jacobi` and write agreement.json")
    parser.add_argument("--progress", action="store_true",
                        help="show the progress bar even when stderr is not a terminal")
    parser.set_defaults(handler=command_libcosim)

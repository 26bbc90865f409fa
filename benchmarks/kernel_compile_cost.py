"""What each Pythran kernel costs to compile: CPU seconds and peak memory, one kernel at a time,
and the wall time of compiling them all in parallel as a build does.

    python -m benchmarks.kernel_compile_cost [--kernel NAME ...] [--flags "..."] [--parallel]
                                             [--only-parallel] [--workers 2] [--json FILE]

Each kernel is compiled by the build's own command and flags
(``subjugator.build.kernels``: ``PYTHRAN_COMMAND``, ``PYTHRAN_FLAGS``, an empty
``PYTHRANRC``) into a temporary directory, so the twins beside the sources are left as
they are.  The figures are those of ``/usr/bin/time -v`` on that command: user + system CPU
seconds of the whole process tree (Pythran and its g++), and the peak resident set size of
its largest process (g++'s cc1plus).  CPU seconds are what a loaded machine changes least;
the wall time of ``--parallel`` depends on what else runs.

``--parallel`` copies ``fmus/`` into a temporary directory without its twins and runs
``compile_kernels`` there with ``--workers`` threads (a build's own scheduling), and
reports its wall time and the CPU seconds of all its compiles together; it always uses
the build's flags (``--flags`` applies to the one-at-a-time compiles only).
"""
from __future__ import annotations

import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from subjugator.build import kernels as build
from subjugator.fmus.common.compiled import EXT_SUFFIX

TIME_COMMAND = "/usr/bin/time"


def _field(report: str, label: str) -> float:
    match = re.search(rf"^\s*{re.escape(label)}:\s*([0-9.:]+)\s*$", report, re.MULTILINE)
    if match is None:
        raise RuntimeError(f"/usr/bin/time -v printed no {label!r}")
    return float(match.group(1))


def measure_kernel(kernel: build.Kernel, flags: tuple[str, ...] = build.PYTHRAN_FLAGS,
                   root: Path = build.SOURCES) -> dict:
    """Compile ``kernel`` once with ``flags`` into a temporary directory under /usr/bin/time -v;
    its costs."""
    with tempfile.TemporaryDirectory(prefix="kernel-cost-") as directory, \
            tempfile.NamedTemporaryFile("w", suffix=".pythranrc") as rc:
        output = Path(directory) / (kernel.source.stem + "_cost" + EXT_SUFFIX)
        command = [TIME_COMMAND, "-v", *build.PYTHRAN_COMMAND, *flags,
                   kernel.source.name, "-o", str(output)]
        start = time.perf_counter()
        done = subprocess.run(command, cwd=kernel.source.parent, env={**os.environ, "PYTHRANRC": rc.name},
                              capture_output=True, text=True)
        wall = time.perf_counter() - start
        if done.returncode != 0 or not output.is_file():
            raise RuntimeError(f"{kernel.name(root)} did not compile:\n{done.stderr[-3000:]}")
        size = output.stat().st_size
    report = done.stderr
    return {"kernel": kernel.name(root), "cpu_s": round(_field(report, "User time (seconds)")
                                                    + _field(report, "System time (seconds)"), 1),
            "peak_rss_mb": round(_field(report, "Maximum resident set size (kbytes)") / 1024),
            "wall_s": round(wall, 1), "twin_kb": round(size / 1024)}


def measure_parallel(workers: int, sources: Path = build.SOURCES) -> dict:
    """Compile every kernel of a twin-free copy of ``sources`` with ``compile_kernels``; wall and CPU."""
    with tempfile.TemporaryDirectory(prefix="kernel-parallel-") as directory:
        root = Path(directory) / sources.name
        shutil.copytree(sources, root, ignore=shutil.ignore_patterns("*.so", "*.pyd", "__pycache__"))
        kernels = build.find_kernels(root)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        build.compile_kernels(kernels, root, workers=workers)
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return {"workers": workers, "kernels": len(kernels), "wall_s": round(wall, 1), "cpu_s": round(cpu, 1),
            "peak_rss_mb": round(after.ru_maxrss / 1024)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m benchmarks.kernel_compile_cost",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--kernel", action="append", default=[],
                        help="a kernel's module stem, e.g. sliding_law_kernel (default: every kernel)")
    parser.add_argument("--parallel", action="store_true", help="also time the parallel build of all kernels")
    parser.add_argument("--only-parallel", action="store_true", help="time only the parallel build")
    parser.add_argument("--workers", type=int, default=2, help="threads of the parallel build (default 2)")
    parser.add_argument("--flags", help="compile with these Pythran flags instead of the build's "
                        f"(default: {' '.join(build.PYTHRAN_FLAGS)!r}), e.g. to compare -O2")
    parser.add_argument("--root", type=Path, default=build.SOURCES,
                        help="the fmus/ tree whose kernels are measured (default: this checkout's), e.g. "
                             "one extracted with git archive to measure an earlier commit")
    parser.add_argument("--json", help="write the figures to this file as well")
    args = parser.parse_args(argv)
    flags = tuple(args.flags.split()) if args.flags else build.PYTHRAN_FLAGS
    results: dict = {"kernels": [], "flags": " ".join(flags), "root": str(args.root),
                     "load_average_before": os.getloadavg()}
    if not args.only_parallel:
        found = build.find_kernels(args.root)
        chosen = [k for k in found if not args.kernel or k.source.stem in args.kernel]
        if args.kernel and len(chosen) != len(args.kernel):
            parser.error(f"no kernel among {args.kernel}; kernels: {', '.join(k.source.stem for k in found)}")
        print("| kernel | CPU s | peak RSS MB | wall s | twin KB |\n|---|---|---|---|---|", flush=True)
        for kernel in chosen:
            row = measure_kernel(kernel, flags, args.root)
            results["kernels"].append(row)
            print(f"| {row['kernel']} | {row['cpu_s']} | {row['peak_rss_mb']} | {row['wall_s']} | "
                  f"{row['twin_kb']} |", flush=True)
        print(f"| total | {round(sum(r['cpu_s'] for r in results['kernels']), 1)} | | | |")
    if args.parallel or args.only_parallel:
        results["parallel"] = measure_parallel(args.workers, args.root)
        p = results["parallel"]
        print(f"parallel build of {p['kernels']} kernels on {p['workers']} workers: wall {p['wall_s']} s, "
              f"CPU {p['cpu_s']} s, largest process {p['peak_rss_mb']} MB", flush=True)
    results["load_average_after"] = os.getloadavg()
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

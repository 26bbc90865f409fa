"""`make bench-figures`: what the figures add to `subjugator run`, as a ratio in one run.

    python -m benchmarks.figures_cost [--pairs 5] [--checkout DIR] [--label TEXT]
        [--out results/benchmarks/figures.json]

Alternates fresh whole processes of the default `subjugator run` (the paper's 300 s
run with its seven figures) and the same run with `--no-plots`, ``--pairs`` times
(the order swapped every pair, so both see the same load), and reports the median of
the pairs' ratios of wall time and of CPU time (the processes' and their children's,
the figure worker's included).  The target is a default run at most 1.3 x the same
run without figures, wall.  ``--checkout`` times another checkout's code (its own
build/fmus) for a before-and-after; the machine and its load average at the start
and at the end are recorded, since other processes stretch every wall time here.
A Markdown summary goes beside the JSON file.
"""
from __future__ import annotations

import argparse
import os
import resource
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import median

from subjugator.paths import REPO
from subjugator.process import subjugator_command
from subjugator.reports.files import write_json

from .machine import describe

#: The default run with its figures, at most this multiple of the same run without them.
TARGET_RATIO = 1.3
PLOTTED, UNPLOTTED = "plots", "no_plots"


def _interpreter(checkout: Path) -> str:
    """The Python that runs ``checkout``'s code: this one for this checkout, else the
    checkout's own venv's."""
    if checkout == REPO.resolve():
        return sys.executable
    python = checkout / ".venv" / "bin" / "python"
    if not python.exists():
        raise SystemExit(f"--checkout {checkout}: no .venv/bin/python there (make build in that checkout makes it)")
    return str(python)


def _timed(checkout: Path, args: list[str]) -> dict:
    """Wall and CPU time of ``subjugator ARGS`` run with ``checkout``'s code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([_interpreter(checkout), *subjugator_command(*args)[1:]], cwd=checkout,
                          capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(args)} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    return {"wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)}


def measure(pairs: int, checkout: Path, stop_time: float | None) -> dict:
    """``pairs`` alternating pairs of the run with and without its figures."""
    stop = ["--stop-time", repr(stop_time), "--tracking-bound", "inf"] if stop_time is not None else []
    variants = {PLOTTED: [], UNPLOTTED: ["--no-plots"]}
    result: dict = {"machine_at_start": describe(), "checkout": str(checkout), "pairs": []}
    with tempfile.TemporaryDirectory(prefix="bench-figures-") as scratch:
        for k in range(pairs):
            order = list(variants) if k % 2 == 0 else list(variants)[::-1]
            pair = {name: _timed(checkout, ["run", "--force", "--out", str(Path(scratch) / name), *stop,
                                            *variants[name]]) for name in order}
            figures = sorted(p.name for p in (Path(scratch) / PLOTTED).glob("*.png"))
            pair.update(ratio=pair[PLOTTED]["wall_s"] / pair[UNPLOTTED]["wall_s"],
                        ratio_cpu=pair[PLOTTED]["cpu_s"] / pair[UNPLOTTED]["cpu_s"], figures=len(figures),
                        load_average_1_min=os.getloadavg()[0])
            result["pairs"].append(pair)
            print(f"  pair {k + 1}: with figures {pair[PLOTTED]['wall_s']:.2f} s (CPU {pair[PLOTTED]['cpu_s']:.2f} s), "
                  f"without {pair[UNPLOTTED]['wall_s']:.2f} s (CPU {pair[UNPLOTTED]['cpu_s']:.2f} s): "
                  f"ratio {pair['ratio']:.3f} (CPU {pair['ratio_cpu']:.3f}), {len(figures)} figures", flush=True)
    runs = result["pairs"]
    result.update({f"{name}_{kind}_median_s": median(p[name][f"{kind}_s"] for p in runs)
                   for name in variants for kind in ("wall", "cpu")})
    result.update(ratio_median=median(p["ratio"] for p in runs), ratio_cpu_median=median(p["ratio_cpu"] for p in runs),
                  ratio_range=[min(p["ratio"] for p in runs), max(p["ratio"] for p in runs)],
                  machine_at_end=describe())
    result["target"] = {"value": result["ratio_median"], "target": TARGET_RATIO,
                        "met": result["ratio_median"] <= TARGET_RATIO}
    return result


def markdown(result: dict, command: str) -> str:
    """The summary beside the JSON file."""
    start, end = result["machine_at_start"], result["machine_at_end"]
    load = lambda m: ", ".join(f"{x:.1f}" for x in m["load_average_1_5_15_min"])  # noqa: E731
    verdict = "met" if result["target"]["met"] else "**not met**"
    lines = [f"# The figures' cost: `subjugator run` with and without its figures ({result.get('label') or 'this checkout'})",
             "", f"Made by `{command}`: {len(result['pairs'])} alternating pairs of fresh whole processes, "
             f"the paper's {result.get('stop_time') or 300:g} s run with its figures (the default) and with `--no-plots`; "
             "medians.", "",
             f"Machine: {start['cpu_model']}, {start['logical_cores']} logical cores, Python {start['python']}; "
             f"load average (1, 5, 15 min) {load(start)} at the start, {load(end)} at the end.", "",
             "| | wall, s | CPU, s (with children) |", "|---|---|---|",
             f"| `subjugator run` (7 figures) | {result['plots_wall_median_s']:.2f} | {result['plots_cpu_median_s']:.2f} |",
             f"| `subjugator run --no-plots` | {result['no_plots_wall_median_s']:.2f} | "
             f"{result['no_plots_cpu_median_s']:.2f} |",
             f"| ratio, median of the pairs | **{result['ratio_median']:.3f}** (pairs {result['ratio_range'][0]:.3f}-"
             f"{result['ratio_range'][1]:.3f}) | {result['ratio_cpu_median']:.3f} |", "",
             f"Target: with figures at most {TARGET_RATIO} x without, wall: {verdict}.", "",
             "| pair | with figures, wall / CPU s | without, wall / CPU s | ratio wall | ratio CPU | 1-min load after |",
             "|---|---|---|---|---|---|"]
    for k, p in enumerate(result["pairs"], 1):
        lines.append(f"| {k} | {p[PLOTTED]['wall_s']:.2f} / {p[PLOTTED]['cpu_s']:.2f} | "
                     f"{p[UNPLOTTED]['wall_s']:.2f} / {p[UNPLOTTED]['cpu_s']:.2f} | {p['ratio']:.3f} | "
                     f"{p['ratio_cpu']:.3f} | {p['load_average_1_min']:.1f} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=5)
    parser.add_argument("--checkout", type=Path, default=REPO, help="time this checkout's code (default: this one)")
    parser.add_argument("--label", default=None, help="what the checkout is, for the summary's title")
    parser.add_argument("--stop-time", type=float, default=None, help="a shorter run, for a quick check")
    parser.add_argument("--out", type=Path, default=REPO / "results" / "benchmarks" / "figures.json")
    args = parser.parse_args(argv)
    command = "python -m benchmarks.figures_cost " + shlex.join(argv if argv is not None else sys.argv[1:])
    result = measure(args.pairs, args.checkout.resolve(), args.stop_time)
    result.update(command=command.strip(), label=args.label, stop_time=args.stop_time)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    write_json(result, args.out)
    args.out.with_suffix(".md").write_text(markdown(result, command.strip()), encoding="utf-8")
    print(f"with figures / without: {result['ratio_median']:.3f} wall, {result['ratio_cpu_median']:.3f} CPU "
          f"(target <= {TARGET_RATIO}: {'met' if result['target']['met'] else 'not met'}); {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

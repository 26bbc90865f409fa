"""Whether fmpy's own host runs every FMI 3.0 FMU of ours, again and again: ``fmpy
simulate`` (its command line, a fresh process each time) on each FMU in build/fmus3,
``--runs`` times (50), counting the runs that abort.

A run aborts if fmpy exits other than 0, if its stderr says the process crashed or
aborted (subjugator.process.ABORT_TEXT: heap corruption, a fatal Python error, a
signal), or if its result file is missing or does not reach the stop time.  The proxy
FMUs need their other end: the HIL proxy's runs talk to ``subjugator hil-serve`` (one
board, started for them, its port given as the ``port`` start value), the ROS 2 proxy's
to ``subjugator ros2-serve`` (its DDS domain as ``domain_id``); both with ``max_miss_share``
1, so that a missed deadline is counted and not fatal: this measures fmpy's hosting of
the FMU, not the machine's real time (benchmarks/hil_realtime.py does); those runs go one at a time, as one board or node serves one proxy.  The others run
``--jobs`` at a time (2: the machine is shared).  Wall times are per run, the process's
start included, and depend on the load recorded beside them (benchmarks/machine.py).

Writes ``fmi3_simulate.json`` and ``fmi3_simulate.md`` into ``--out``:

    python -m benchmarks.fmi3_simulate --out results/benchmarks [--runs 50] [--jobs 2]
"""
from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Iterator

import numpy as np

from benchmarks.machine import describe
from subjugator.external.servers import hil_board, ros2_node
from subjugator.paths import FMU3_DIRECTORY
from subjugator.process import abort_text

STOP_TIME = 1.0
#: How long one run may take before it counts as an abort (hung), s.
TIMEOUT_S = 120.0


@contextlib.contextmanager
def other_end(name: str) -> Iterator[list[str]]:
    """The start values that connect a proxy FMU to its board or node, started here;
    none for the other FMUs."""
    if name == "SubjugatorHILProxy":
        with hil_board() as port:
            yield ["--start-values", "port", str(port), "max_miss_share", "1"]
    elif name == "SubjugatorROS2Proxy":
        with ros2_node() as domain:
            yield ["--start-values", "domain_id", str(domain), "max_miss_share", "1"]
    else:
        yield []


def one_run(fmu: Path, options: list[str], folder: Path, index: int) -> dict:
    """One ``fmpy simulate``: whether it aborted (and why), and its wall time."""
    output = folder / f"{fmu.stem}_{index}.csv"
    command = [sys.executable, "-m", "fmpy.cli", "simulate", str(fmu), "--stop-time", str(STOP_TIME),
               "--output-file", str(output), *options]
    start = time.perf_counter()
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=TIMEOUT_S, cwd=folder)
    except subprocess.TimeoutExpired:
        return {"aborted": True, "why": f"no end within {TIMEOUT_S:g} s", "wall_s": TIMEOUT_S}
    wall = time.perf_counter() - start
    why = None
    if done.returncode != 0:
        why = f"exit {done.returncode}: {(done.stderr or done.stdout).strip().splitlines()[-1:]}"
    elif abort_text(done.stderr):
        why = abort_text(done.stderr)[0]
    elif not output.is_file():
        why = "no result file"
    else:
        times = np.loadtxt(output, delimiter=",", skiprows=1, usecols=0, ndmin=1)
        if times.size < 2 or not np.isclose(times[-1], STOP_TIME):
            why = f"the result ends at {times[-1] if times.size else 'no row'}, not {STOP_TIME:g} s"
    output.unlink(missing_ok=True)
    return {"aborted": why is not None, "why": why, "wall_s": wall}


def measure(fmu: Path, runs: int, jobs: int, folder: Path) -> dict:
    """``runs`` runs of one FMU: aborts, their reasons, median and largest wall time."""
    with other_end(fmu.stem) as options:
        parallel = 1 if options else jobs
        with ThreadPoolExecutor(max_workers=parallel) as pool:
            results = list(pool.map(lambda i: one_run(fmu, options, folder, i), range(runs)))
    walls = [r["wall_s"] for r in results]
    return {"fmu": fmu.name, "runs": runs, "aborts": sum(r["aborted"] for r in results),
            "reasons": sorted({r["why"] for r in results if r["aborted"]}),
            "median_wall_s": statistics.median(walls), "max_wall_s": max(walls), "parallel": parallel,
            "other_end": {"SubjugatorHILProxy": "subjugator hil-serve", "SubjugatorROS2Proxy":
                          "subjugator ros2-serve"}.get(fmu.stem)}


def markdown(report: dict) -> str:
    lines = ["# `fmpy simulate` on every FMI 3.0 FMU", "",
             f"Written by `python -m benchmarks.fmi3_simulate` (benchmarks/fmi3_simulate.py): "
             f"{report['runs']} runs of `fmpy simulate --stop-time {STOP_TIME:g}` per FMU in `build/fmus3`, "
             f"each a fresh process; up to {report['jobs']} at a time, on {report['machine']['logical_cores']} CPUs "
             f"(load {', '.join(f'{x:.1f}' for x in report['machine']['load_average_1_5_15_min'])} at the end); "
             f"fmpy {report['machine']['fmpy']}.  An abort is a non-zero exit, crash or abort text on "
             f"stderr, or a result that does not reach the stop time.  The HIL proxy ran against "
             f"`subjugator hil-serve`, the ROS 2 proxy against `subjugator ros2-serve`, started by the "
             f"benchmark, one run at a time, with `max_miss_share` 1 (a missed deadline is counted, not "
             f"fatal: the real-time figures are results/hil's and results/ros2's).", "",
             f"**{report['total_aborts']} aborts in {report['total_runs']} runs.**", "",
             "| FMU | runs | aborts | median wall (s) | largest wall (s) | other end |",
             "|---|---|---|---|---|---|"]
    for row in report["fmus"]:
        lines.append(f"| {row['fmu']} | {row['runs']} | {row['aborts']} | {row['median_wall_s']:.2f} | "
                     f"{row['max_wall_s']:.2f} | {row['other_end'] or '-'} |")
    reasons = [(row["fmu"], why) for row in report["fmus"] for why in row["reasons"]]
    if reasons:
        lines += ["", "Reasons:", ""] + [f"- {fmu}: {why}" for fmu, why in reasons]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks"))
    parser.add_argument("--runs", type=int, default=50)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--fmu-dir", type=Path, default=FMU3_DIRECTORY)
    args = parser.parse_args(argv)
    fmus = sorted(args.fmu_dir.glob("*.fmu"))
    if not fmus:
        print(f"benchmarks.fmi3_simulate: no FMU in {args.fmu_dir}: run `subjugator build --fmi 3`", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="fmi3_simulate_") as folder:
        rows = []
        for fmu in fmus:
            rows.append(measure(fmu, args.runs, args.jobs, Path(folder)))
            print(f"{fmu.name}: {rows[-1]['aborts']} aborts in {args.runs} runs", file=sys.stderr)
    report = {"runs": args.runs, "jobs": args.jobs, "stop_time_s": STOP_TIME, "fmus": rows,
              "total_runs": sum(r["runs"] for r in rows), "total_aborts": sum(r["aborts"] for r in rows),
              "machine": describe()}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "fmi3_simulate.json").write_text(json.dumps(report, indent=2) + "\n")
    (args.out / "fmi3_simulate.md").write_text(markdown(report))
    print(f"{report['total_aborts']} aborts in {report['total_runs']} runs: {args.out / 'fmi3_simulate.md'}")
    return 0 if report["total_aborts"] == 0 else 1


if __name__ == "__main__":
    sys.exit(main())

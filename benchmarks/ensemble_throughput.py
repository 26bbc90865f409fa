"""`make bench-ensemble`: the ensemble executor against the process executor, as a ratio in one run.

    python -m benchmarks.ensemble_throughput [--seeds 125] [--pairs 1] [--stop-time 300]
        [--workers 2] [--scales 0.5,1,2,4] [--out results/benchmarks/ensemble.json]

The Monte Carlo study's grid (hydrodynamic scales x SMC and PD x ``--seeds`` noise seeds:
1,000 runs by default) at the paper scenario's 300 s, through both executors on
``--workers`` workers: one `subjugator sweep` of the whole grid per executor, ``--pairs``
times, the order swapped every pair (process first, then ensemble first), so that both
see the same load.  Reported: each block's wall and CPU time (the sweep and its run
processes) and their ratio, process / ensemble; the ratio of the totals; runs per
minute; whether every block's table (every metric of every run) is the same from both;
the machine and its load at the start and the end.  The
target is the ensemble at least 10 x faster (wall).  A Markdown summary goes beside
the JSON file.
"""
from __future__ import annotations

import argparse
import os
import resource
import subprocess
import tempfile
import time
from pathlib import Path
from statistics import median

from subjugator.paths import PAPER_SYSTEM, REPO
from subjugator.process import subjugator_command
from subjugator.reports.files import write_json

from .machine import describe

#: The ensemble executor at least this many times faster than the process executor (wall).
TARGET_SPEED_UP = 10.0
EXECUTORS = ("local", "ensemble")


def _sweep(executor: str, scales: str, seeds: int, stop_time: float, workers: int, out: Path) -> dict:
    """Wall and CPU time of one sweep (the grid, both controllers), and its table."""
    args = ["sweep", "--system", str(PAPER_SYSTEM), "--grid", f"plant.hydro_scale={scales}",
            "--grid", "controller=smc,pd", "--seeds", str(seeds), "--stop-time", repr(stop_time),
            "--workers", str(workers), "--no-plots", "--executor", executor, "--out", str(out)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(subjugator_command(*args), cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0, 1):           # 1: some run failed or lost the path; the table says
        raise RuntimeError(f"{' '.join(args)} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    table = (out / "table.csv").read_text(encoding="utf-8")
    return {"wall_s": wall, "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
            "runs": len(table.splitlines()) - 1, "stderr": done.stderr.strip().splitlines()[-3:], "table": table}


def measure(seeds: int, pairs: int, stop_time: float, workers: int, scales: str) -> dict:
    result: dict = {"machine_at_start": describe(), "seeds": seeds, "scales": scales, "stop_time_s": stop_time,
                    "workers": workers, "blocks": []}
    with tempfile.TemporaryDirectory(prefix="bench-ensemble-") as scratch:
        for k in range(pairs):
            order = EXECUTORS if k % 2 == 0 else EXECUTORS[::-1]
            block = {name: _sweep(name, scales, seeds, stop_time, workers, Path(scratch) / f"{name}-{k}")
                     for name in order}
            same = block["local"].pop("table") == block["ensemble"].pop("table")
            block.update(pair=k + 1, order=list(order), tables_equal=same,
                         ratio=block["local"]["wall_s"] / block["ensemble"]["wall_s"],
                         ratio_cpu=block["local"]["cpu_s"] / block["ensemble"]["cpu_s"],
                         load_average_1_min=os.getloadavg()[0])
            result["blocks"].append(block)
            print(f"  pair {k + 1}: process {block['local']['wall_s']:.1f} s (CPU {block['local']['cpu_s']:.1f}), "
                  f"ensemble {block['ensemble']['wall_s']:.1f} s (CPU {block['ensemble']['cpu_s']:.1f}): "
                  f"ratio {block['ratio']:.2f} (CPU {block['ratio_cpu']:.2f}), tables equal: {same}", flush=True)
    blocks = result["blocks"]
    totals = {name: {kind: sum(b[name][f"{kind}_s"] for b in blocks) for kind in ("wall", "cpu")}
              for name in EXECUTORS}
    runs = sum(b["local"]["runs"] for b in blocks)
    result.update(runs=runs, totals_s=totals, ratio_total=totals["local"]["wall"] / totals["ensemble"]["wall"],
                  ratio_total_cpu=totals["local"]["cpu"] / totals["ensemble"]["cpu"],
                  ratio_median=median(b["ratio"] for b in blocks),
                  runs_per_minute={name: 60.0 * runs / totals[name]["wall"] for name in EXECUTORS},
                  tables_equal=all(b["tables_equal"] for b in blocks), machine_at_end=describe())
    result["target"] = {"value": result["ratio_total"], "target": TARGET_SPEED_UP,
                        "met": result["ratio_total"] >= TARGET_SPEED_UP}
    return result


def markdown(result: dict) -> str:
    lines = ["# The ensemble executor against the process executor", "",
             "Made by `python -m benchmarks.ensemble_throughput` (`make bench-ensemble`). "
             f"{result['runs']} runs of the paper's system through each executor, {result['stop_time_s']:g} s each "
             f"(the Monte Carlo grid: scales {result['scales']} x SMC and PD x {result['seeds']} seeds, "
             f"{len(result['blocks'])} time(s)), on {result['workers']} workers, the executors alternated.", "",
             "| pair | process wall [s] | ensemble wall [s] | ratio (wall) | ratio (CPU) | tables equal | load (1 min) |",
             "|---|---|---|---|---|---|---|"]
    for b in result["blocks"]:
        lines.append(f"| {b['pair']} | {b['local']['wall_s']:.1f} | {b['ensemble']['wall_s']:.1f} | "
                     f"{b['ratio']:.2f} | {b['ratio_cpu']:.2f} | {b['tables_equal']} | {b['load_average_1_min']:.1f} |")
    m, t = result["machine_at_start"], result["target"]
    lines += ["", f"Total: process {result['totals_s']['local']['wall']:.0f} s, ensemble "
              f"{result['totals_s']['ensemble']['wall']:.0f} s: **{result['ratio_total']:.2f} x** (CPU "
              f"{result['ratio_total_cpu']:.2f} x; median of the blocks {result['ratio_median']:.2f} x); "
              f"{result['runs_per_minute']['local']:.0f} against {result['runs_per_minute']['ensemble']:.0f} runs/min. "
              f"Target {t['target']:g} x: {'met' if t['met'] else '**not met**'}. Every metric of every run the same "
              f"from both executors: {result['tables_equal']}.", "",
              f"Machine: {m['cpu_model']}, {m['logical_cores']} logical cores, Python {m['python']}, numpy "
              f"{m['numpy']}; load average {m['load_average_1_5_15_min'][0]:.1f} at the start, "
              f"{result['machine_at_end']['load_average_1_5_15_min'][0]:.1f} at the end.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=125)
    parser.add_argument("--pairs", type=int, default=1)
    parser.add_argument("--stop-time", type=float, default=300.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scales", default="0.5,1,2,4")
    parser.add_argument("--out", type=Path, default=REPO / "results" / "benchmarks" / "ensemble.json")
    args = parser.parse_args(argv)
    result = measure(args.seeds, args.pairs, args.stop_time, args.workers, args.scales)
    write_json(result, args.out)
    args.out.with_suffix(".md").write_text(markdown(result), encoding="utf-8")
    print(markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

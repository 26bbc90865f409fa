"""The scale measurements (the per-step floor, one whole run, sweep throughput), part of
`make bench` (benchmarks/run_benchmarks.py):

* the floor: the paper's graph of stand-in FMUs (orchestration/build/stand_ins.py:
  the same 4 components, 50 connections and declared Real connectors, no model),
  stepped by the same master, against the paper's system, alternating in fresh
  processes; the project's per-step cost is given as a multiple of the floor's.
  The stand-ins are plain pythonfmu slaves (the floor as the target defines it); the project's FMUs
  let the wrapper read and write their stores directly (fmi_direct_store), so the
  floor of stand-ins that do the same is measured too and reported beside it;
* one 300 s run as a whole process (`subjugator run --no-plots`), writing the
  45 MB CSV as before and writing Parquet every 0.1 s, alternating;
* sweep throughput on 2 workers (the bench-throughput study: 300 s paper runs): the
  local executor and a Dask LocalCluster of 2 worker processes (1 thread each, started beforehand),
  in alternating pairs (three, so that the ratio is a median of three: one pair
  swings by 5 % or more here), and the local executor on 1 worker.

Each figure is taken from runs that alternate, so that they see the same machine
load; the load average is recorded with them.

    python -m benchmarks.scale [--runs 12] [--repeats 2] [--out results.json]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import median

from subjugator.paths import PAPER_SYSTEM, REPO
from subjugator.process import subjugator_command
from subjugator.studies.catalogue.bench_throughput import STUDY as THROUGHPUT

#: The scale targets on this 2-core machine.
TARGET_SWEEP_RUNS_PER_MIN = 45.0
TARGET_WHOLE_RUN_S = 2.5
TARGET_FLOOR_MULTIPLE = 2.5
TARGET_DASK_SHORTFALL = 0.10

CLUSTER = """
import sys, time
from distributed import LocalCluster
cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                       local_directory=sys.argv[1])
print(cluster.scheduler_address, flush=True)
sys.stdin.read()
cluster.close()
"""


def _timed(command: list[str]) -> tuple[float, float]:
    """Wall time and the CPU time of the command's processes (children included)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode not in (0,):
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}): {done.stderr[-2000:]}")
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


STOP: list[str] = []     # ["--stop-time", T] for a quick check (main's --stop-time)


def _worker(system: Path | None) -> dict:
    command = [sys.executable, "-m", "benchmarks.worker", "master", *STOP] + (["--system", str(system)] if system else [])
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def floor(scratch: Path, repeats: int) -> dict:
    from subjugator.build.stand_ins import build_stand_in_system
    from subjugator.ssp import read_ssd
    paper = read_ssd(PAPER_SYSTEM)
    systems = {"project": None, "floor": build_stand_in_system(paper, scratch / "stand_ins"),
               "floor_direct": build_stand_in_system(paper, scratch / "stand_ins_direct", direct_store=True)}
    pairs = []
    for k in range(repeats):
        order = list(systems) if k % 2 == 0 else list(systems)[::-1]
        found = {name: _worker(systems[name]) for name in order}
        steps = found["project"]["steps"]
        pairs.append({name: {"loop_us_per_step": 1e6 * r["loop_s"] / steps,
                             "loop_cpu_us_per_step": 1e6 * r["loop_cpu_s"] / steps} for name, r in found.items()})
    multiple = median(p["project"]["loop_us_per_step"] / p["floor"]["loop_us_per_step"] for p in pairs)
    multiple_cpu = median(p["project"]["loop_cpu_us_per_step"] / p["floor"]["loop_cpu_us_per_step"] for p in pairs)
    direct = median(p["project"]["loop_us_per_step"] / p["floor_direct"]["loop_us_per_step"] for p in pairs)
    return {"pairs": pairs, "multiple": multiple, "multiple_cpu": multiple_cpu, "multiple_direct": direct,
            "floor_direct_us_per_step": median(p["floor_direct"]["loop_us_per_step"] for p in pairs),
            "floor_us_per_step": median(p["floor"]["loop_us_per_step"] for p in pairs),
            "floor_cpu_us_per_step": median(p["floor"]["loop_cpu_us_per_step"] for p in pairs),
            "project_us_per_step": median(p["project"]["loop_us_per_step"] for p in pairs),
            "project_cpu_us_per_step": median(p["project"]["loop_cpu_us_per_step"] for p in pairs)}


def whole_runs(scratch: Path, repeats: int) -> dict:
    variants = {"default": [], "csv": ["--format", "csv", "--output-interval", "0"]}
    times: dict[str, list] = {name: [] for name in variants}
    for k in range(repeats):
        for name in (list(variants) if k % 2 == 0 else list(variants)[::-1]):
            wall, cpu = _timed(subjugator_command("run", "--no-plots", "--out", str(scratch / name), *STOP,
                                                  *variants[name]))
            times[name].append({"wall_s": wall, "cpu_s": cpu})
    return {name: {"runs": runs, "wall_median_s": median(r["wall_s"] for r in runs),
                   "cpu_median_s": median(r["cpu_s"] for r in runs),
                   "command": "subjugator run --no-plots " + " ".join(variants[name])}
            for name, runs in times.items()}


def _sweep(out: Path, runs: int, workers: int, scheduler: str | None) -> dict:
    """The bench-throughput study (orchestration/studies/catalogue/bench_throughput.py: 12
    scales) over as many noise seeds as ``runs`` runs take."""
    seeds = max(1, -(-runs // len(THROUGHPUT.parts[0].grid[0].split(","))))
    options = ["--scheduler", scheduler] if scheduler else ["--workers", str(workers)]
    options += ["--seeds", str(seeds)] if seeds > 1 else []
    runs = len(THROUGHPUT.parts[0].grid[0].split(",")) * seeds
    command = subjugator_command("study", THROUGHPUT.name, "--no-plots", "--out", str(out), *STOP, *options)
    load = os.getloadavg()[0]
    wall, cpu = _timed(command)
    return {"workers": workers, "executor": "dask" if scheduler else "local", "runs": runs, "wall_s": wall,
            "cpu_s": cpu, "runs_per_minute": 60.0 * runs / wall, "load_average_1_min": load,
            "tables": (out / "table.csv").read_bytes()}


def sweeps(scratch: Path, runs: int, pairs: int) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(REPO), os.environ.get("PYTHONPATH")) if p))
    with open(scratch / "cluster.log", "w") as log:     # its workers' heartbeats to the closed scheduler, at the end
        cluster = subprocess.Popen([sys.executable, "-c", CLUSTER, str(scratch / "dask")], cwd=scratch, env=env,
                                   stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=log, text=True)
        try:
            address = cluster.stdout.readline().strip()
            if not address:
                raise RuntimeError(f"the LocalCluster did not start: {(scratch / 'cluster.log').read_text()[-2000:]}")
            found: dict[str, list] = {"local": [], "dask": []}
            for k in range(pairs):
                for name in (("local", "dask") if k % 2 == 0 else ("dask", "local")):
                    found[name].append(_sweep(scratch / f"{name}{k}", runs, 2, address if name == "dask" else None))
        finally:
            cluster.stdin.close()
            cluster.wait(timeout=60)
    one = _sweep(scratch / "one", max(1, runs // 2), 1, None)
    tables = {r.pop("tables") for group in found.values() for r in group}
    one.pop("tables")
    best = {name: max(r["runs_per_minute"] for r in group) for name, group in found.items()}
    ratios = [d["runs_per_minute"] / loc["runs_per_minute"] for loc, d in zip(found["local"], found["dask"])]
    return {"local_2": found["local"], "dask_2": found["dask"], "local_1": one,
            "local_2_runs_per_minute": best["local"], "dask_2_runs_per_minute": best["dask"],
            "dask_over_local": median(ratios), "tables_identical": len(tables) == 1}


def measure(runs: int, repeats: int, with_sweeps: bool = True, stop_time: float | None = None) -> dict:
    """Every figure of the module docstring (the sweeps unless ``with_sweeps`` is False)."""
    STOP[:] = [] if stop_time is None else ["--stop-time", str(stop_time)]
    result: dict = {"load_average_at_start": os.getloadavg(), "stop_time": stop_time}
    with tempfile.TemporaryDirectory(prefix="bench_scale_") as scratch:
        print("floor: stand-in FMUs against the paper's ...", flush=True)
        result["floor"] = floor(Path(scratch), 2 * repeats + 1)
        print("one 300 s run as a whole process, CSV and Parquet ...", flush=True)
        result["whole_run"] = whole_runs(Path(scratch), 2 * repeats + 1)
        if with_sweeps:
            print(f"sweeps of {runs} runs: local and Dask on 2 workers, local on 1 ...", flush=True)
            result["sweeps"] = sweeps(Path(scratch), runs, 2 * repeats - 1)
    result["load_average_at_end"] = os.getloadavg()
    result["targets"] = targets(result)
    return result


def targets(result: dict) -> dict:
    whole, fl = result["whole_run"]["default"], result["floor"]
    found = {
        "whole_run_s": {"value": whole["wall_median_s"], "target": TARGET_WHOLE_RUN_S,
                        "met": whole["wall_median_s"] <= TARGET_WHOLE_RUN_S},
        "floor_multiple": {"value": fl["multiple"], "target": TARGET_FLOOR_MULTIPLE,
                           "met": fl["multiple"] <= TARGET_FLOOR_MULTIPLE},
    }
    if "sweeps" in result:
        sweep = result["sweeps"]
        shortfall = 1.0 - sweep["dask_over_local"]
        found["sweep_2_workers_runs_per_minute"] = {"value": sweep["local_2_runs_per_minute"],
                                                    "target": TARGET_SWEEP_RUNS_PER_MIN,
                                                    "met": sweep["local_2_runs_per_minute"] >= TARGET_SWEEP_RUNS_PER_MIN}
        found["dask_shortfall"] = {"value": shortfall, "target": TARGET_DASK_SHORTFALL,
                                   "met": shortfall <= TARGET_DASK_SHORTFALL}
    return found


def _verdict(verdict: dict) -> str:
    return "met" if verdict["met"] else "**not met**"


def readme_lines(result: dict | None) -> list[str]:
    """results/benchmarks/report.md's section of these figures."""
    if not result:
        return ["## Scale", "", "Not measured."]
    fl, whole, t = result["floor"], result["whole_run"], result["targets"]
    load = ", ".join(f"{x:.2f}" for x in result["load_average_at_start"])
    lines = ["## Scale: floor, one whole run, sweep throughput", "",
             f"`python -m benchmarks.scale` (load average at its start {load}; at its end "
             + ", ".join(f"{x:.2f}" for x in result["load_average_at_end"]) + ").", "",
             "| figure | measured | target | verdict |", "|---|---|---|---|",
             f"| the project's per-step cost / the floor's (the paper's graph of stand-in FMUs, same master) | "
             f"{fl['multiple']:.2f} (CPU time: {fl['multiple_cpu']:.2f}) | <= {TARGET_FLOOR_MULTIPLE} | "
             f"{_verdict(t['floor_multiple'])} |",
             f"| the same, against stand-ins that also let the wrapper reach their store (fmi_direct_store, "
             f"as the project's FMUs do; not the issue's floor) | {fl['multiple_direct']:.2f} | | |",
             f"| one 300 s run, whole process, default output (Parquet about every 0.1 s; `{whole['default']['command']}`) | "
             f"{whole['default']['wall_median_s']:.2f} s (CPU {whole['default']['cpu_median_s']:.2f} s) | "
             f"<= {TARGET_WHOLE_RUN_S} s | {_verdict(t['whole_run_s'])} |"]
    if "sweeps" in result:
        sw = result["sweeps"]
        lines += [f"| sweep of 300 s paper runs, 2 workers, local executor | {sw['local_2_runs_per_minute']:.1f} runs/min"
                  f" | >= {TARGET_SWEEP_RUNS_PER_MIN:.0f} | {_verdict(t['sweep_2_workers_runs_per_minute'])} |",
                  f"| Dask LocalCluster of 2 worker processes / local executor, same sweep | "
                  f"{sw['dask_over_local']:.3f} ({sw['dask_2_runs_per_minute']:.1f} runs/min at best) | "
                  f">= {1 - TARGET_DASK_SHORTFALL:.2f} | {_verdict(t['dask_shortfall'])} |"]
    lines += ["", f"Per step (medians of {len(fl['pairs'])} alternating pairs of fresh processes, the stepping loop "
              f"alone): floor {fl['floor_us_per_step']:.1f} us (CPU {fl['floor_cpu_us_per_step']:.1f} us), "
              f"direct-store floor {fl['floor_direct_us_per_step']:.1f} us, the "
              f"project {fl['project_us_per_step']:.1f} us (CPU {fl['project_cpu_us_per_step']:.1f} us).  "
              f"The whole 300 s run writing the 45 MB full-rate CSV (`{whole['csv']['command']}`): "
              f"{whole['csv']['wall_median_s']:.2f} s (CPU {whole['csv']['cpu_median_s']:.2f} s)."]
    if "sweeps" in result:
        sw = result["sweeps"]
        runs = sw["local_2"][0]["runs"]
        lines += ["", f"Sweeps of {runs} runs of 300 s (`subjugator study bench-throughput --seeds N`), "
                  "alternating: local on 2 workers "
                  + ", ".join(f"{r['runs_per_minute']:.1f}" for r in sw["local_2"]) + " runs/min, Dask "
                  + ", ".join(f"{r['runs_per_minute']:.1f}" for r in sw["dask_2"]) + " runs/min (load average "
                  + ", ".join(f"{r['load_average_1_min']:.1f}" for r in sw["local_2"] + sw["dask_2"])
                  + " at their starts), Dask over local pair by pair "
                  + ", ".join(f"{d['runs_per_minute'] / loc['runs_per_minute']:.3f}"
                              for loc, d in zip(sw["local_2"], sw["dask_2"]))
                  + f" (the ratio is their median); local on 1 worker ({sw['local_1']['runs']} runs) {sw['local_1']['runs_per_minute']:.1f} runs/min.  "
                  f"The 2-worker sweeps' tables are identical: {sw['tables_identical']}.  On an idle machine "
                  f"the local sweep's CPU time, {sw['local_2'][0]['cpu_s'] / sw['local_2'][0]['runs']:.2f} s per run "
                  f"(client and run processes), would allow {2 * 60 * sw['local_2'][0]['runs'] / sw['local_2'][0]['cpu_s']:.1f}"
                  " runs/min on 2 cores."]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=24, help="300 s runs per 2-worker sweep (half on 1 worker)")
    parser.add_argument("--repeats", type=int, default=2, help="alternations of each A/B pair")
    parser.add_argument("--out", default=None, help="write the figures as JSON here")
    parser.add_argument("--stop-time", type=float, default=None, help="shorter runs, for a quick check")
    args = parser.parse_args(argv)
    result = measure(args.runs, args.repeats, stop_time=args.stop_time)
    text = json.dumps(result, indent=2)
    if args.out:
        Path(args.out).write_text(text + "\n", encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

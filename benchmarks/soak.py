"""`make soak`: many Monte Carlo runs through both executors, watched for leaks.

    python -m benchmarks.soak [--runs 10000] [--stop-time 30] [--workers 2] [--sample 20]
        [--out results/benchmarks/soak.json]

``--runs`` runs of the Monte Carlo grid (hydrodynamic scales 0.5, 1, 2, 4 x SMC and PD
x runs / 8 noise seeds, ``--stop-time`` s each: the study's 30 s by default) as one
`subjugator sweep` on ``--workers`` workers, through the process executor and then the
ensemble executor.  While each runs, every second: the resident set size (RSS) of each
of its run processes and how many runs have finished.  It checks, per executor:

* each run process's RSS stays flat after warm-up (the first 10 % of the runs): the
  largest RSS of each tenth of the remaining runs at most 10 % above that of the first
  tenth (an ensemble worker's RSS rises and falls with each batch, so peaks are compared);
* no crash: the sweep ends, every run is in its table, none failed;
* nothing leaked: after the sweep no run process is left, and none of the folders its
  run processes worked in (the sweep's scratch in the temporary directory);
* every run's result is present, and a sample of ``--sample`` runs, each run again alone
  (its own `subjugator run`, through the FMUs), gives the same metrics to the bit.

Writes the verdict (JSON and Markdown) and a plot of RSS against runs beside ``--out``.
"""
from __future__ import annotations

import argparse
import csv
import json
import random
import shlex
import subprocess
import tempfile
import threading
import time
from pathlib import Path

import psutil

from subjugator.paths import PAPER_SYSTEM, REPO
from subjugator.process import subjugator_command
from subjugator.reports.files import write_json

from .machine import describe

EXECUTORS = ("local", "ensemble")
WARM_UP = 0.10            # of the runs
FLAT = 0.10               # RSS growth allowed after warm-up
WINDOWS = 10
#: The per-run fields of metrics.json that say where and how fast, not what the run computed.
NOT_RESULTS = ("command", "wall_time_s", "cpu_time_s", "loop_time_s", "setup_time_s", "created", "out")


class Sampler(threading.Thread):
    """Every second, the RSS of each run process under ``pid`` and the runs finished."""

    def __init__(self, pid: int, runs_folder: Path) -> None:
        super().__init__(daemon=True)
        self.root, self.runs_folder = psutil.Process(pid), runs_folder
        self.samples: list[dict] = []
        self.workers: set[int] = set()
        self.scratch: set[str] = set()           # the run processes' working folders
        self.stop = threading.Event()

    def run(self) -> None:
        while not self.stop.wait(1.0):
            try:
                children = self.root.children(recursive=True)
            except psutil.NoSuchProcess:
                return
            done = sum(1 for d in self.runs_folder.glob("*/outcome.json")) if self.runs_folder.is_dir() else 0
            for child in children:
                try:
                    if "subjugator.studies.pool" in " ".join(child.cmdline()):
                        self.workers.add(child.pid)
                        self.scratch.add(child.cwd())
                        self.samples.append({"t": time.time(), "pid": child.pid, "runs": done,
                                             "rss_mb": child.memory_info().rss / 2 ** 20})
                except psutil.NoSuchProcess:
                    pass


def flatness(samples: list[dict], runs: int) -> dict:
    """Per run process: the largest RSS of each tenth of the runs after warm-up, and the
    growth of the largest over the first tenth's."""
    verdict = {}
    start = WARM_UP * runs
    width = (runs - start) / WINDOWS
    for pid in sorted({s["pid"] for s in samples}):
        mine = [s for s in samples if s["pid"] == pid and s["runs"] >= start]
        peaks = [max((s["rss_mb"] for s in mine if start + w * width <= s["runs"] < start + (w + 1) * width),
                     default=None) for w in range(WINDOWS)]
        peaks = [p for p in peaks if p is not None]
        if len(peaks) < 2:
            verdict[str(pid)] = {"peaks_mb": peaks, "growth": None, "flat": None}
            continue
        growth = max(peaks[1:]) / peaks[0] - 1.0
        verdict[str(pid)] = {"peaks_mb": peaks, "growth": growth, "flat": growth <= FLAT}
    return verdict


def _metrics(folder: Path, keys: list[str] | None = None) -> dict:
    """metrics.json's results (``keys``, default all but NOT_RESULTS); {} if it is missing."""
    path = folder / "metrics.json"
    data = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    return {k: data.get(k) for k in (keys or [k for k in data if k not in NOT_RESULTS])}


def rerun_sample(out: Path, count: int, seed: int) -> dict:
    """``count`` runs of the sweep in ``out`` run again alone; which differ."""
    folders = sorted(p for p in (out / "runs").iterdir() if (p / "metrics.json").is_file())
    chosen = random.Random(seed).sample(folders, min(count, len(folders)))
    differing = []
    with tempfile.TemporaryDirectory(prefix="soak-rerun-") as scratch:
        for folder in chosen:
            command = json.loads((folder / "metrics.json").read_text(encoding="utf-8"))["command"]
            words = shlex.split(command)[2:]                      # after "subjugator run"
            where = words.index("--out")
            words[where + 1] = str(Path(scratch) / folder.name)
            subprocess.run(subjugator_command("run", *words), cwd=REPO, capture_output=True, text=True)
            kept = _metrics(folder)
            if _metrics(Path(scratch) / folder.name, list(kept)) != kept:
                differing.append(folder.name)
    return {"sampled": [f.name for f in chosen], "differing": differing}


def soak(executor: str, runs: int, stop_time: float, workers: int, sample: int, scratch: Path) -> dict:
    out = scratch / executor
    args = ["sweep", "--system", str(PAPER_SYSTEM), "--grid", "plant.hydro_scale=0.5,1,2,4",
            "--grid", "controller=smc,pd", "--seeds", str(max(1, runs // 8)), "--stop-time", repr(stop_time),
            "--workers", str(workers), "--no-plots", "--executor", executor, "--out", str(out)]
    start = time.perf_counter()
    sweep = subprocess.Popen(subjugator_command(*args), cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True)
    sampler = Sampler(sweep.pid, out / "runs")
    sampler.start()
    stdout, stderr = sweep.communicate()
    wall = time.perf_counter() - start
    sampler.stop.set()
    sampler.join()
    time.sleep(1.0)
    left = sorted(pid for pid in sampler.workers if psutil.pid_exists(pid)
                  and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE)
    with open(out / "table.csv", newline="", encoding="utf-8") as handle:
        table = list(csv.DictReader(handle))
    failed = [row["run"] for row in table if row["status"] == "failed"]
    planned = 8 * max(1, runs // 8)
    flat = flatness(sampler.samples, planned)
    rerun = rerun_sample(out, sample, 2026)
    checks = {"rss_flat": bool(flat) and all(v["flat"] is True for v in flat.values()),
              "no_crash": sweep.returncode in (0, 1) and not failed and len(table) == planned,
              "no_leaked_process": not left,
              "no_leaked_scratch": bool(sampler.scratch) and not any(Path(d).exists() for d in sampler.scratch),
              "every_result_present": len(table) == planned and len(list((out / "runs").glob("*/metrics.json"))) == planned,
              "sample_equals_rerun": not rerun["differing"] and len(rerun["sampled"]) == min(sample, planned)}
    return {"executor": executor, "runs": planned, "wall_s": wall, "runs_per_minute": 60.0 * planned / wall,
            "returncode": sweep.returncode, "failed": failed, "stderr_tail": stderr.strip().splitlines()[-3:],
            "workers_seen": sorted(sampler.workers), "left_running": left, "scratch": sorted(sampler.scratch), "flatness": flat, "rerun": rerun,
            "checks": checks, "passed": all(checks.values()), "samples": sampler.samples}


def plot(results: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    figure, axes = plt.subplots(1, len(results), figsize=(6.0 * len(results), 3.6), squeeze=False)
    for axis, result in zip(axes[0], results):
        for n, pid in enumerate(sorted({s["pid"] for s in result["samples"]})):
            mine = [s for s in result["samples"] if s["pid"] == pid]
            axis.plot([s["runs"] for s in mine], [s["rss_mb"] for s in mine], lw=0.8, label=f"run process {n + 1}")
        axis.axvline(WARM_UP * result["runs"], color="0.5", ls=":", lw=0.8, label="end of warm-up")
        axis.set(title=f"{result['executor']} executor: {result['runs']} runs", xlabel="runs finished",
                 ylabel="RSS [MB]")
        axis.set_ylim(bottom=0)
        axis.grid(alpha=0.3)
        axis.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=130)
    plt.close(figure)


def markdown(result: dict) -> str:
    lines = ["# Soak: Monte Carlo runs through both executors", "",
             f"Made by `python -m benchmarks.soak --runs {result['runs_asked']}` (`make soak` runs 10,000). "
             f"{result['stop_time_s']:g} s runs of the paper's system, the Monte Carlo grid, "
             f"{result['workers']} workers; RSS sampled every second (`soak_rss.png`).", "",
             "| executor | runs | wall [s] | runs/min | RSS flat | no crash | no leaked process | no leaked scratch | every result | sample = rerun |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in result["executors"]:
        c = r["checks"]
        lines.append(f"| {r['executor']} | {r['runs']} | {r['wall_s']:.0f} | {r['runs_per_minute']:.0f} | "
                     f"{c['rss_flat']} | {c['no_crash']} | {c['no_leaked_process']} | {c['no_leaked_scratch']} | "
                     f"{c['every_result_present']} | {c['sample_equals_rerun']} |")
    lines += ["", "RSS growth after warm-up, per run process (largest RSS of each tenth of the runs "
              "against the first tenth's; at most 10 %):", ""]
    for r in result["executors"]:
        for pid, v in r["flatness"].items():
            peaks = ", ".join(f"{p:.0f}" for p in v["peaks_mb"])
            growth = "n/a" if v["growth"] is None else f"{100 * v['growth']:+.1f} %"
            lines.append(f"* {r['executor']}, process {pid}: {growth} (peaks {peaks} MB)")
    m = result["machine_at_start"]
    lines += ["", f"Verdict: {'passed' if result['passed'] else '**not passed**'}.", "",
              f"Machine: {m['cpu_model']}, {m['logical_cores']} logical cores, Python {m['python']}; shared with "
              f"other work: load average {m['load_average_1_5_15_min'][0]:.1f} at the start, "
              f"{result['machine_at_end']['load_average_1_5_15_min'][0]:.1f} at the end.", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=10000)
    parser.add_argument("--stop-time", type=float, default=30.0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sample", type=int, default=20)
    parser.add_argument("--out", type=Path, default=REPO / "results" / "benchmarks" / "soak.json")
    args = parser.parse_args(argv)
    result = {"runs_asked": args.runs, "stop_time_s": args.stop_time, "workers": args.workers,
              "machine_at_start": describe(), "executors": []}
    with tempfile.TemporaryDirectory(prefix="soak-") as scratch:
        for executor in EXECUTORS:
            found = soak(executor, args.runs, args.stop_time, args.workers, args.sample, Path(scratch))
            result["executors"].append(found)
            print(f"  {executor}: {found['runs']} runs in {found['wall_s']:.0f} s, checks {found['checks']}", flush=True)
    result.update(machine_at_end=describe(), passed=all(r["passed"] for r in result["executors"]))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot(result["executors"], args.out.with_name("soak_rss.png"))
    write_json(result, args.out)
    args.out.with_suffix(".md").write_text(markdown(result), encoding="utf-8")
    print(markdown(result))
    return 0 if result["passed"] else 1


if __name__ == "__main__":
    raise SystemExit(main())

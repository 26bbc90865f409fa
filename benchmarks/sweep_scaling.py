"""How a sweep scales with workers: the bench-scaling study
(orchestration/studies/catalogue/bench_scaling.py) with --workers 1 and 2.

The target is at least 1.7 times faster with 2 workers than with 1.
Each sweep runs in its own process and writes its own table; all tables
are compared bit for bit as well.  The machine's load average is
recorded before and after, and so is the parallelism the machine actually
offers (two CPU-bound loops at once against one): other processes on the
cores slow the 2-worker sweep more than the 1-worker one.

    .venv/bin/python benchmarks/sweep_scaling.py [--out results/robustness/scaling.json]
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM, REPO
from subjugator.process import subjugator_command
from subjugator.studies.catalogue.bench_scaling import STUDY as SCALING

PART = SCALING.parts[0]

#: Each worker count is timed this many times, alternating, and the fastest
#: counts: other processes on a shared machine only ever add time.
REPEATS = 2


#: A CPU-bound loop of about a second, the probe of how many cores are free.
SPIN = "x = 0\nfor i in range(20_000_000):\n    x += i\n"


def free_parallelism() -> float:
    """2 t(one loop) / t(two loops at once): 2.0 on two idle cores, 1.0 when
    other work leaves one; no sweep can scale beyond it."""
    def timed(copies: int) -> float:
        start = time.perf_counter()
        children = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(copies)]
        for child in children:
            child.wait()
        return time.perf_counter() - start
    return round(2.0 * timed(1) / timed(2), 2)


def private_system(scratch: Path) -> Path:
    """A copy of the paper's system and of build/fmus in ``scratch``, so that a
    rebuild of build/fmus during the benchmark cannot change its runs."""
    (scratch / "build").mkdir()
    shutil.copytree(FMU_DIRECTORY, scratch / "build" / "fmus")
    (scratch / "systems").mkdir()
    return Path(shutil.copy2(PAPER_SYSTEM, scratch / "systems" / "paper.ssd"))


def timed_sweep(workers: int, out: Path, system: Path) -> float:
    command = subjugator_command("study", SCALING.name, "--systems", str(system.parent),
                                 "--fmu-dir", str(system.parent.parent / "build" / "fmus"),
                                 "--workers", str(workers), "--no-plots", "--out", str(out))
    start = time.perf_counter()
    subprocess.run(command, cwd=REPO, check=True, stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "results" / "robustness" / "scaling.json"))
    args = parser.parse_args()
    load_before = os.getloadavg()
    free_before = free_parallelism()
    times: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory(prefix="sweep_scaling_") as scratch:
        system = private_system(Path(scratch))
        for repeat in range(REPEATS):
            for workers in (1, 2):
                out = Path(scratch) / "sweeps" / f"w{workers}_{repeat}"
                times[workers].append(timed_sweep(workers, out, system))
        tables = {p.read_bytes() for p in (Path(scratch) / "sweeps").glob("*/table.csv")}
        identical = len(tables) == 1
        runs = next(iter(tables)).decode().strip().split("\n")[1:]
    wall_one, wall_two = min(times[1]), min(times[2])
    result = {
        "command": "python benchmarks/sweep_scaling.py",
        "study": SCALING.name, "grid": " ".join(f"--grid {g}" for g in PART.grid), "stop_time_s": PART.stop_time,
        "runs": len(runs),
        "cpu_count": os.cpu_count(),
        "wall_times_1_worker_s": [round(t, 2) for t in times[1]],
        "wall_times_2_workers_s": [round(t, 2) for t in times[2]],
        "wall_time_1_worker_s": round(wall_one, 2), "wall_time_2_workers_s": round(wall_two, 2),
        "speedup": round(wall_one / wall_two, 3), "target_speedup": 1.7,
        "tables_identical": identical,
        "free_parallelism_before": free_before, "free_parallelism_after": free_parallelism(),
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

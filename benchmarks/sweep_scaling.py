"""How the sweep scales with workers: the same small grid with --workers 1 and 2.

The issue asks for at least 1.7 times faster with 2 workers than with 1.
Each sweep runs in its own process and writes its own table; the tables of
the two are compared bit for bit as well.  The machine's load average is
recorded before and after, since other processes on the cores slow the
2-worker sweep more than the 1-worker one.

    .venv/bin/python benchmarks/sweep_scaling.py [--out results/robustness/scaling.json]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
#: Four runs of 30 s (3000 steps): long enough that process start-up (about
#: 2 s per run) is a small part, short enough for a minute or two in all.
GRID = ["--grid", "plant.hydro_scale=0.75,1,1.5,2", "--grid", "controller=smc"]
STOP_TIME = "30"


def timed_sweep(workers: int, out: Path) -> float:
    command = [sys.executable, "-m", "orchestration.cli", "sweep", *GRID, "--stop-time", STOP_TIME,
               "--workers", str(workers), "--no-plots", "--out", str(out)]
    start = time.perf_counter()
    subprocess.run(command, cwd=REPO, check=True, stderr=subprocess.DEVNULL, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "results" / "robustness" / "scaling.json"))
    args = parser.parse_args()
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="sweep_scaling_") as scratch:
        one, two = Path(scratch) / "one", Path(scratch) / "two"
        wall_one = timed_sweep(1, one)
        wall_two = timed_sweep(2, two)
        identical = (one / "table.csv").read_bytes() == (two / "table.csv").read_bytes()
    result = {
        "command": "python benchmarks/sweep_scaling.py",
        "grid": " ".join(GRID), "stop_time_s": float(STOP_TIME), "runs": 4,
        "cpu_count": os.cpu_count(),
        "wall_time_1_worker_s": round(wall_one, 2), "wall_time_2_workers_s": round(wall_two, 2),
        "speedup": round(wall_one / wall_two, 3), "target_speedup": 1.7,
        "tables_identical": identical,
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
    }
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""What `subjugator run --live` costs a run: the paper's 300 s scenario, unpaced, with and
without the live view, a Foxglove WebSocket client subscribed to every channel.

The issue's bound: the view costs at most 10 % of the run's wall time.  Two measures:

* the wall time of runs with the view against runs without it, alternated, N pairs
  (`wall_time_s` of metrics.json: load, initialise, run), medians compared; on a shared
  machine this difference is as noisy as the machine's load;
* the processor time (user and system) of those runs, likewise: less sensitive to the other
  processes on a shared machine than the wall time, and what the view adds to the work;
* the time the run spends in the view's own hooks (`live_busy_s` of metrics.json: message
  building, CDR serialisation, handing them to the server), as a share of that run's wall
  time: what the view takes from the loop, whatever else the machine does.

    .venv/bin/python benchmarks/live_view.py [--pairs 3] [--out results/live]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))      # run as a script from anywhere
from subjugator.paths import REPO  # noqa: E402
from subjugator.process import subjugator_command  # noqa: E402
from subjugator.ros2.live_client import LiveSubscriber  # noqa: E402

LIMIT = 0.10          # the bound on the view's share of the run's wall time
DEFAULT_OUT = "results/live"


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def one_run(out: Path, live: bool) -> dict:
    command = ["run", "--no-plots", "--out", str(out), "--force"]
    subscriber = None
    if live:
        port = free_port()
        command += ["--live", f"127.0.0.1:{port}"]
        subscriber = LiveSubscriber(port)
        subscriber.start()
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    began = time.perf_counter()
    subprocess.run(subjugator_command(*command), cwd=REPO, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    process_wall = time.perf_counter() - began
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    metrics = json.loads((out / "metrics.json").read_text())
    figures = {"wall_time_s": metrics["wall_time_s"], "steps": metrics["steps"], "process_wall_s": process_wall,
               "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)}
    if subscriber is not None:
        subscriber.stop.set()
        subscriber.join(timeout=5)
        figures.update(live_busy_s=metrics["live_busy_s"], live_publications=metrics["live_publications"],
                       received=subscriber.count, channels=sorted(c["topic"] for c in subscriber.channels.values()),
                       client_connected=subscriber.connected.is_set(),
                       busy_share=metrics["live_busy_s"] / metrics["wall_time_s"])
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", type=int, default=3)
    parser.add_argument("--out", default=DEFAULT_OUT)
    args = parser.parse_args()
    out = REPO / args.out
    out.mkdir(parents=True, exist_ok=True)
    load_before = os.getloadavg()
    plain, live = [], []
    with tempfile.TemporaryDirectory(prefix="live_view_") as scratch:
        for i in range(args.pairs):
            plain.append(one_run(Path(scratch) / f"plain{i}", live=False))
            live.append(one_run(Path(scratch) / f"live{i}", live=True))
    plain_wall = statistics.median(r["wall_time_s"] for r in plain)
    live_wall = statistics.median(r["wall_time_s"] for r in live)
    share = statistics.median(r["busy_share"] for r in live)
    plain_cpu = statistics.median(r["cpu_s"] for r in plain)
    live_cpu = statistics.median(r["cpu_s"] for r in live)
    summary = {"command": "python benchmarks/live_view.py" + ("" if args.pairs == 3 else f" --pairs {args.pairs}"),
               "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "cpu_count": os.cpu_count(),
               "platform": platform.platform(), "limit_share": LIMIT,
               "load_average_before": [round(x, 2) for x in load_before],
               "load_average_after": [round(x, 2) for x in os.getloadavg()],
               "plain_wall_median_s": plain_wall, "live_wall_median_s": live_wall,
               "wall_overhead": live_wall / plain_wall - 1.0, "busy_share_median": share,
               "plain_cpu_median_s": plain_cpu, "live_cpu_median_s": live_cpu,
               "cpu_overhead": live_cpu / plain_cpu - 1.0,
               "limit_met": live_wall / plain_wall - 1.0 <= LIMIT and live_cpu / plain_cpu - 1.0 <= LIMIT,
               "plain": plain, "live": live}
    (out / "metrics.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    rows = [f"| {i} | {p['wall_time_s']:.2f} s | {l['wall_time_s']:.2f} s | {p['cpu_s']:.2f} s | {l['cpu_s']:.2f} s "
            f"| {l['live_busy_s']:.3f} s ({100 * l['busy_share']:.2f} %) | {l['live_publications']} | {l['received']} |"
            for i, (p, l) in enumerate(zip(plain, live))]
    text = "\n".join([
        "# What the live view costs a run", "",
        f"Written by `{summary['command']}` on {summary['date']}, {summary['cpu_count']} CPUs, {summary['platform']}; "
        f"load average {summary['load_average_before']} before, {summary['load_average_after']} after.", "",
        "The paper's 300 s scenario, unpaced (30 000 steps), alternately without and with `--live` (at most "
        "10 publications a second of wall time, seven state topics each), a Foxglove WebSocket client "
        "subscribed to every channel.  Wall: metrics.json's `wall_time_s` (load, initialise, run); processor: "
        "the run process's user and system time.", "",
        "| pair | wall, plain | wall, --live | processor, plain | processor, --live | time in the view's hooks "
        "(share of its run's wall) | publications | messages the client received |",
        "|---|---|---|---|---|---|---|---|", *rows, "",
        f"Medians: wall {plain_wall:.2f} s plain, {live_wall:.2f} s with the view "
        f"(**{100 * summary['wall_overhead']:+.1f} %**, as noisy as the machine's load); processor "
        f"{plain_cpu:.2f} s plain, {live_cpu:.2f} s with the view (**{100 * summary['cpu_overhead']:+.1f} %**); "
        f"time in the view's hooks {100 * share:.2f} % of the run's wall.  Bound: {100 * LIMIT:g} % on both the "
        f"wall and the processor time: {'met' if summary['limit_met'] else 'NOT met'}.", "",
        "Full figures: `metrics.json` in this directory.", ""])
    (out / "README.md").write_text(text, encoding="utf-8")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())

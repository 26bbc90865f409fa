"""Real time with the board in the loop: 60 s of the paper's scenario at factor 1.

The controller is the HIL proxy FMU talking to ``subjugator hil-serve`` over
loopback UDP, with the proxy's default 5 ms deadline; the run is paced with
``--real-time 1``.  The issue asks for a p99 step lateness of at most 2 ms
and no missed deadline on an idle machine.  The machine's load average is
recorded before and after, because other processes on the cores delay both
the master and hil-serve.

    .venv/bin/python benchmarks/hil_realtime.py [--out results/hil] [--stop-time 60]
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))      # run as a script from anywhere
from fmus.controller.hil_proxy import DEADLINE  # noqa: E402  (the proxy's default deadline)

P99_LATENESS_LIMIT_S = 0.002      # the target
COMPONENTS = {"guidance": "SubjugatorGuidance", "controller": "SubjugatorHILProxy",
              "plant": "SubjugatorPlant", "estimator": "SubjugatorEKF"}


def start_hil_serve() -> tuple[subprocess.Popen, int]:
    server = subprocess.Popen([sys.executable, "-m", "orchestration.cli", "hil-serve", "--port", "0"],
                              cwd=REPO, stdout=subprocess.PIPE, text=True)
    line = server.stdout.readline()
    if "listening on udp://" not in line:
        raise RuntimeError(f"hil-serve did not start: {line!r}")
    return server, int(line.rsplit(":", 1)[1])


def run(fmus: Path, out: Path, port: int, stop_time: float, factor: float) -> dict:
    command = [sys.executable, "-m", "orchestration.cli", "run", "--real-time", str(factor),
               "--stop-time", str(stop_time), "--no-plots", "--out", str(out),
               "--set", f"controller.port={port}"]
    for name, model in COMPONENTS.items():
        command += ["--replace", f"{name}={fmus / (model + '.fmu')}"]
    subprocess.run(command, cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    metrics = json.loads((out / "metrics.json").read_text())
    columns = (out / "timeseries.csv").read_text().split("\n", 1)[0].split(",")
    trips = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1,
                       usecols=[columns.index("controller.round_trip_s")])[1:]
    metrics["round_trip_p50_s"] = float(np.percentile(trips, 50))
    metrics["round_trip_p99_s"] = float(np.percentile(trips, 99))
    metrics["round_trip_max_s"] = float(np.max(trips))
    return metrics


def readme(summary: dict) -> str:
    ms = lambda key: f"{1e3 * summary[key]:.3f} ms"   # noqa: E731
    verdict = "met" if summary["target_met"] else "NOT met"
    return f"""# Real-time hardware-in-the-loop run

Written by `{summary['command']}` on {summary['date']}.

60 s of the paper's scenario (guidance, plant and EKF as FMUs; controller =
`SubjugatorHILProxy` talking over loopback UDP to `subjugator hil-serve`,
deadline {summary['deadline_s'] * 1e3:g} ms), paced at factor {summary['real_time_factor']:g}
(`subjugator run --real-time {summary['real_time_factor']:g}`), 10 ms steps.

| figure | measured | target |
|---|---|---|
| step lateness p50 | {ms('lateness_p50_s')} | |
| step lateness p99 | {ms('lateness_p99_s')} | <= 2 ms |
| step lateness max | {ms('lateness_max_s')} | |
| overruns (steps later than one step) | {summary['overruns']} of {summary['steps']} | |
| missed deadlines | {summary['missed_deadlines']} | 0 |
| rejected replies | {summary['rejected_replies']} | |
| round trip p50 / p99 / max | {ms('round_trip_p50_s')} / {ms('round_trip_p99_s')} / {ms('round_trip_max_s')} | < deadline |
| wall time | {summary['wall_time_s']:.2f} s | {summary['stop_time_s']:g} s |

Target {verdict}.  Load average (1, 5, 15 min) before: {summary['load_average_before']},
after: {summary['load_average_after']}, on {summary['cpu_count']} CPUs
({summary['platform']}).  The target is stated for an idle machine; with a
load average above the CPU count, other processes take the cores from the
master and from hil-serve, and late steps and missed deadlines follow.

Full figures: `metrics.json` in this directory.
"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "results" / "hil"))
    parser.add_argument("--stop-time", type=float, default=60.0, help="s of simulated time")
    parser.add_argument("--factor", type=float, default=1.0, help="real-time factor")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="hil_realtime_") as scratch:
        fmus = Path(scratch) / "fmus"
        subprocess.run([sys.executable, "-m", "orchestration.cli", "build", "--out", str(fmus)],
                       cwd=REPO, check=True, stdout=subprocess.DEVNULL)
        server, port = start_hil_serve()
        try:
            metrics = run(fmus, Path(scratch) / "run", port, args.stop_time, args.factor)
        finally:
            server.kill()
            server.wait()
    summary = {
        "command": "python benchmarks/hil_realtime.py" + ("" if args.stop_time == 60.0 else f" --stop-time {args.stop_time:g}")
                   + ("" if args.factor == 1.0 else f" --factor {args.factor:g}"),
        "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "stop_time_s": args.stop_time, "deadline_s": DEADLINE,
        "real_time_factor": metrics["real_time_factor"], "steps": metrics["steps"],
        "wall_time_s": metrics["wall_time_s"],
        "lateness_p50_s": metrics["lateness_p50_s"], "lateness_p99_s": metrics["lateness_p99_s"],
        "lateness_max_s": metrics["lateness_max_s"], "overruns": metrics["overruns"],
        "missed_deadlines": metrics["controller.missed_deadlines"],
        "rejected_replies": metrics["controller.rejected_replies"],
        "round_trip_p50_s": metrics["round_trip_p50_s"], "round_trip_p99_s": metrics["round_trip_p99_s"],
        "round_trip_max_s": metrics["round_trip_max_s"],
        "p99_lateness_limit_s": P99_LATENESS_LIMIT_S,
        "target_met": metrics["lateness_p99_s"] <= P99_LATENESS_LIMIT_S
                      and metrics["controller.missed_deadlines"] == 0,
        "cpu_count": os.cpu_count(), "platform": platform.platform(),
        "load_average_before": [round(x, 2) for x in load_before],
        "load_average_after": [round(x, 2) for x in os.getloadavg()],
        "run_metrics": metrics,
    }
    (out / "metrics.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / "README.md").write_text(readme(summary), encoding="utf-8")
    print(json.dumps({k: v for k, v in summary.items() if k != "run_metrics"}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())

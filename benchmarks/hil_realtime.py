"""Real time with the board in the loop: 60 s of the paper's scenario at factor 1.

The controller is the HIL proxy FMU talking to ``subjugator hil-serve`` over
loopback UDP (or, with ``--transport ros2``, the ROS 2 proxy FMU talking to
``subjugator ros2-serve`` over DDS on the loopback, docs/ros2.md), with the
proxy's default 5 ms deadline; the run is paced with ``--real-time 1``.  The issue
asks for a p99 step lateness of at most 2 ms
and no missed deadline on an idle machine.  The machine's load average is
recorded before and after, because other processes on the cores delay both
the master and hil-serve.

    .venv/bin/python benchmarks/hil_realtime.py [--out results/hil] [--stop-time 60] [--transport ros2]

The run is made twice: with the default scheduling, and with the master and
hil-serve in the SCHED_FIFO real-time class (``chrt -f 10``, needs
CAP_SYS_NICE), as a HIL rig would run them.  The second separates what the
loop can do from what a busy machine lets it do; if chrt is refused, the
report says so.

The proxy's ``max_miss_share`` is set to 1 here: a burst of misses on a busy
machine would otherwise fail the run (docs/hil_protocol.md), and this
benchmark measures all 60 s whatever happens, counting the misses instead.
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

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))      # run as a script from anywhere
from subjugator.fmus.common.ros2_link import LOOPBACK_CONFIG  # noqa: E402
from subjugator.fmus.controller.hil_proxy_fmu import DEADLINE, MAX_MISS_SHARE, MISS_WINDOW  # noqa: E402  (its defaults)
from subjugator.paths import REPO  # noqa: E402
from subjugator.process import subjugator_command  # noqa: E402

P99_LATENESS_LIMIT_S = 0.002      # the target
#: Real-time priority with --fifo: above every normal process, below the kernel's own threads (50).
FIFO_PRIORITY = 10
#: Per transport: the default output folder, the proxy FMU, and how the loop is named.
TRANSPORTS = {"udp": ("results/hil", "SubjugatorHILProxy", "loopback UDP to `subjugator hil-serve`"),
              "ros2": ("results/ros2", "SubjugatorROS2Proxy",
                       "DDS on the loopback (CYCLONEDDS_URI: fmus/common/ros2_link.py's LOOPBACK_CONFIG) to "
                       "`subjugator ros2-serve`")}
#: The DDS domain of the ROS 2 runs: one of its own, away from a ROS 2 system's default 0.
ROS2_DOMAIN = 77
COMPONENTS = {"guidance": "SubjugatorGuidance", "plant": "SubjugatorPlant", "estimator": "SubjugatorEKF"}


def start_hil_serve(prefix: list[str]) -> tuple[subprocess.Popen, str]:
    """hil-serve on a free port; the --set that points the proxy at it."""
    server = subprocess.Popen([*prefix, *subjugator_command("hil-serve", "--port", "0")],
                              cwd=REPO, stdout=subprocess.PIPE, text=True)
    line = server.stdout.readline()
    if "listening on udp://" not in line:
        raise RuntimeError(f"hil-serve did not start: {line!r}")
    return server, f"controller.port={int(line.rsplit(':', 1)[1])}"


def start_ros2_serve(prefix: list[str]) -> tuple[subprocess.Popen, str]:
    """ros2-serve on ROS2_DOMAIN (the environment holds the loopback configuration)."""
    server = subprocess.Popen([*prefix, *subjugator_command("ros2-serve", "--domain-id", str(ROS2_DOMAIN))],
                              cwd=REPO, stdout=subprocess.PIPE, text=True)
    line = server.stdout.readline()
    if f"DDS domain {ROS2_DOMAIN}" not in line:
        raise RuntimeError(f"ros2-serve did not start: {line!r}")
    return server, f"controller.domain_id={ROS2_DOMAIN}"


SERVERS = {"udp": start_hil_serve, "ros2": start_ros2_serve}
SERVER_NAMES = {"udp": "hil-serve", "ros2": "ros2-serve"}


def run(fmus: Path, out: Path, target: str, stop_time: float, factor: float, prefix: list[str],
        transport: str) -> dict:
    command = [*prefix, *subjugator_command("run", "--real-time", str(factor),
               "--stop-time", str(stop_time), "--no-plots", "--out", str(out),
               "--format", "csv", "--output-interval", "0",
               "--set", target, "--set", "controller.max_miss_share=1")]
    command += ["--replace", f"controller={fmus / (TRANSPORTS[transport][1] + '.fmu')}"]
    for name, model in COMPONENTS.items():
        command += ["--replace", f"{name}={fmus / (model + '.fmu')}"]
    subprocess.run(command, cwd=REPO, check=True, stdout=subprocess.DEVNULL)
    metrics = json.loads((out / "metrics.json").read_text())
    columns = (out / "timeseries.csv").read_text().split("\n", 1)[0].split(",")
    trips, missed = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1, unpack=True,
                               usecols=[columns.index("controller.round_trip_s"),
                                        columns.index("controller.missed_deadlines")])
    trips = trips[1:]
    # Most misses in any MISS_WINDOW consecutive steps: what the default max_miss_share would judge.
    per_step = np.diff(missed)
    windows = np.convolve(per_step, np.ones(MISS_WINDOW), mode="full")[:len(per_step)]
    metrics["most_misses_in_a_window"] = int(windows.max()) if len(windows) else 0
    metrics["round_trip_p50_s"] = float(np.percentile(trips, 50))
    metrics["round_trip_p99_s"] = float(np.percentile(trips, 99))
    metrics["round_trip_max_s"] = float(np.max(trips))
    return metrics


SCHEDULINGS = {"default": [], "fifo": ["chrt", "-f", str(FIFO_PRIORITY)]}
SCHEDULING_NAMES = {"default": "default (SCHED_OTHER)", "fifo": f"SCHED_FIFO priority {FIFO_PRIORITY}"}


def measure(fmus: Path, scratch: Path, prefix: list[str], stop_time: float, factor: float,
            transport: str = "udp") -> dict:
    """One paced run with its own hil-serve (or ros2-serve); the figures the issue asks for."""
    load_before = os.getloadavg()
    floor = json.loads(subprocess.run([*prefix, sys.executable, str(Path(__file__).with_name("wakeup_floor.py")),
                                       "--duration", str(stop_time / factor)],
                                      check=True, capture_output=True, text=True).stdout)
    server, target = SERVERS[transport](prefix)
    try:
        metrics = run(fmus, scratch, target, stop_time, factor, prefix, transport)
    finally:
        server.kill()
        server.wait()
    keys = ("steps", "wall_time_s", "lateness_p50_s", "lateness_p99_s", "lateness_max_s", "overruns",
            "round_trip_p50_s", "round_trip_p99_s", "round_trip_max_s")
    figures = {key: metrics[key] for key in keys}
    figures["missed_deadlines"] = metrics["controller.missed_deadlines"]
    figures["rejected_replies"] = metrics["controller.rejected_replies"]
    figures["late_replies"] = metrics["controller.late_replies"]
    figures["most_misses_in_a_window"] = metrics["most_misses_in_a_window"]
    figures["target_met"] = (metrics["lateness_p99_s"] <= P99_LATENESS_LIMIT_S
                             and figures["missed_deadlines"] == 0)
    figures["load_average_before"] = [round(x, 2) for x in load_before]
    figures["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    figures["wakeup_floor"] = floor
    figures["run_metrics"] = metrics
    return figures


def readme(summary: dict) -> str:
    runs = summary["runs"]
    done = [name for name in SCHEDULINGS if "steps" in runs[name]]
    ms = lambda name, key: f"{1e3 * runs[name][key]:.3f} ms"   # noqa: E731
    floor = lambda name, key: (f"{runs[name]['wakeup_floor'][key]} of {runs[name]['wakeup_floor']['wakeups']}"  # noqa: E731
                               if "wakeup_floor" in runs[name] else "not measured")
    ms_floor = lambda name, key: (f"{1e3 * runs[name]['wakeup_floor'][key]:.3f} ms"  # noqa: E731
                                  if "wakeup_floor" in runs[name] else "not measured")
    rows = [("step lateness p50", lambda n: ms(n, "lateness_p50_s"), ""),
            ("step lateness p99", lambda n: ms(n, "lateness_p99_s"), "<= 2 ms"),
            ("step lateness max", lambda n: ms(n, "lateness_max_s"), ""),
            ("overruns (steps started more than one step late)",
             lambda n: f"{runs[n]['overruns']} of {runs[n]['steps']}", ""),
            ("missed deadlines", lambda n: str(runs[n]["missed_deadlines"]), "0"),
            (f"most misses in any {MISS_WINDOW} steps (the default max_miss_share fails a run above "
             f"{MAX_MISS_SHARE * MISS_WINDOW:g})", lambda n: str(runs[n]["most_misses_in_a_window"]),
             f"<= {MAX_MISS_SHARE * MISS_WINDOW:g}"),
            ("late replies (valid replies to steps that had missed)", lambda n: str(runs[n]["late_replies"]), ""),
            ("rejected replies (malformed, from another address, or answering no request sent)",
             lambda n: str(runs[n]["rejected_replies"]), "0"),
            ("round trip p50", lambda n: ms(n, "round_trip_p50_s"), ""),
            ("round trip p99", lambda n: ms(n, "round_trip_p99_s"), f"< {summary['deadline_s'] * 1e3:g} ms"),
            ("round trip max", lambda n: ms(n, "round_trip_max_s"), ""),
            ("wall time (load, initialise, run)", lambda n: f"{runs[n]['wall_time_s']:.2f} s", f"{summary['stop_time_s']:g} s"),
            ("target met", lambda n: "yes" if runs[n]["target_met"] else "no", ""),
            ("the machine alone: timer wake-ups more than 5 ms late (`wakeup_floor.py`, same scheduling, "
             "just before the run)", lambda n: floor(n, "later_than_5_ms"), "0"),
            ("the machine alone: wake-ups more than 2 ms late", lambda n: floor(n, "later_than_2_ms"), ""),
            ("the machine alone: latest wake-up", lambda n: ms_floor(n, "lateness_max_s"), ""),
            ("load average before (1, 5, 15 min)", lambda n: str(runs[n]["load_average_before"]), "idle"),
            ("load average after", lambda n: str(runs[n]["load_average_after"]), "")]
    table = ["| figure | " + " | ".join(SCHEDULING_NAMES[n] for n in done) + " | target |",
             "|---|" + "---|" * len(done) + "---|"]
    table += [f"| {label} | " + " | ".join(cell(n) for n in done) + f" | {target} |"
              for label, cell, target in rows]
    skipped = [f"The {SCHEDULING_NAMES[n]} run was not made: {runs[n]['not_run']}." for n in SCHEDULINGS
               if n not in done]
    loads = [x for n in done for x in (runs[n]["load_average_before"][0], runs[n]["load_average_after"][0])]
    if loads and max(loads) > summary["cpu_count"]:
        skipped.append(f"**The machine was busy:** the 1-minute load average reached {max(loads):g} on "
                       f"{summary['cpu_count']} CPUs during these runs (other work on a shared machine), "
                       "so these figures are worse than the loop's own.")
    return "\n".join([
        "# Real-time hardware-in-the-loop run" + (" over ROS 2 (DDS)" if summary["transport"] == "ros2" else ""), "",
        f"Written by `{summary['command']}` on {summary['date']}, {summary['cpu_count']} CPUs, "
        f"{summary['platform']}.", "",
        f"{summary['stop_time_s']:g} s of the paper's scenario (guidance, plant and EKF as FMUs; "
        f"controller = `{TRANSPORTS[summary['transport']][1]}` talking over {TRANSPORTS[summary['transport']][2]}, "
        f"deadline {summary['deadline_s'] * 1e3:g} ms), 10 ms steps, paced with "
        f"`subjugator run --real-time {summary['real_time_factor']:g}` and `--set "
        "controller.max_miss_share=1` (misses are counted, they do not end the run).  Lateness is "
        "how late a step starts against start + t / factor; the round trip is the proxy's wait for "
        "each reply (its `round_trip_s` output).", "",
        *table, "", *skipped, *([""] if skipped else []),
        "The issue states the target for an idle machine.  A load average above the number of CPUs "
        f"means other processes hold the cores: the master and {SERVER_NAMES[summary['transport']]} then wait "
        "to be scheduled, "
        "which is what late steps and missed deadlines measure.  Under SCHED_FIFO they preempt "
        "normal processes; what remains is the loop itself and the virtual machine's own pauses.", "",
        "The rows \"the machine alone\" measure those pauses: a process that only sleeps to each "
        "10 ms tick (`benchmarks/wakeup_floor.py`, cyclictest's method), for as long as the run, with the "
        "run's scheduling, before it.  Each step of the loop needs several such wake-ups (the pacing, the "
        "peer's receive, the proxy's wait), so a machine whose own wake-ups are more than 5 ms late a few "
        "times a minute cannot give zero missed deadlines over a minute, whatever the loop does.", "",
        "Full figures: `metrics.json` in this directory.", ""])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=None, help="default: results/hil, or results/ros2 with --transport ros2")
    parser.add_argument("--stop-time", type=float, default=60.0, help="s of simulated time")
    parser.add_argument("--factor", type=float, default=1.0, help="real-time factor")
    parser.add_argument("--transport", choices=tuple(TRANSPORTS), default="udp",
                        help="udp: the HIL proxy and hil-serve; ros2: the ROS 2 proxy and ros2-serve over DDS")
    args = parser.parse_args()
    default_out = TRANSPORTS[args.transport][0]
    args.out = args.out or default_out
    if args.transport == "ros2":
        os.environ["CYCLONEDDS_URI"] = LOOPBACK_CONFIG     # the proxy's run and the node inherit it
    out = REPO / args.out           # relative to the repository; an absolute path stays
    out.mkdir(parents=True, exist_ok=True)
    runs: dict[str, dict] = {}
    with tempfile.TemporaryDirectory(prefix="hil_realtime_") as scratch:
        fmus = Path(scratch) / "fmus"
        subprocess.run(subjugator_command("build", "--out", str(fmus)),
                       cwd=REPO, check=True, stdout=subprocess.DEVNULL)
        for name, prefix in SCHEDULINGS.items():
            if prefix:
                probe = subprocess.run([*prefix, "true"], capture_output=True, text=True)
                if probe.returncode:
                    runs[name] = {"not_run": f"`{' '.join(prefix)}` refused: {probe.stderr.strip()}"}
                    continue
            runs[name] = measure(fmus, Path(scratch) / name, prefix, args.stop_time, args.factor, args.transport)
    options = ("" if args.stop_time == 60.0 else f" --stop-time {args.stop_time:g}") + \
              ("" if args.factor == 1.0 else f" --factor {args.factor:g}") + \
              ("" if args.out == default_out else f" --out {args.out}") + \
              ("" if args.transport == "udp" else f" --transport {args.transport}")
    summary = {"command": "python benchmarks/hil_realtime.py" + options,
               "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
               "stop_time_s": args.stop_time, "deadline_s": DEADLINE, "real_time_factor": args.factor,
               "transport": args.transport,
               "p99_lateness_limit_s": P99_LATENESS_LIMIT_S,
               "cpu_count": os.cpu_count(), "platform": platform.platform(), "runs": runs}
    (out / "metrics.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
    (out / "README.md").write_text(readme(summary), encoding="utf-8")
    print((out / "README.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())

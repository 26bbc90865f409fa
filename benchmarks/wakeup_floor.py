"""The machine's own real-time floor: how late a sleeping process wakes at a 10 ms period.

A HIL step needs several wake-ups (the master's pacing, the board's or node's receive,
the proxy's wait for the reply).  If the machine itself, with no loop running, wakes a
sleeping process more than a deadline late some times a minute, no loop on it can have
zero misses over that minute: this probe measures that floor, with the same scheduling
(SCHED_OTHER or ``chrt -f``) as the loop it stands beside, in the style of cyclictest.

    python benchmarks/wakeup_floor.py [--duration 60] [--period 0.01]     # prints JSON
"""
from __future__ import annotations

import argparse
import json
import sys
import time

import numpy as np

#: Lateness thresholds reported, s: the HIL proxy's default deadline and the p99 target.
THRESHOLDS_S = (0.002, 0.005)
#: The probe sleeps in slices of at most this, s, and spins the last SPIN_S, so that its own
#: lateness is the machine's, not the sleep's granularity.
SLICE_S, SPIN_S = 0.002, 0.0005


def measure(duration_s: float, period_s: float) -> dict:
    """Wake at every multiple of ``period_s`` for ``duration_s``; the lateness figures."""
    steps = int(round(duration_s / period_s))
    lateness = np.empty(steps)
    start = time.perf_counter()
    for k in range(steps):
        target = start + (k + 1) * period_s
        while (remaining := target - time.perf_counter()) > 0.0:
            if remaining > SPIN_S:
                time.sleep(min(remaining - SPIN_S, SLICE_S))
        lateness[k] = time.perf_counter() - target
    figures = {"wakeups": steps, "period_s": period_s,
               "lateness_p50_s": float(np.median(lateness)), "lateness_p99_s": float(np.percentile(lateness, 99)),
               "lateness_max_s": float(lateness.max())}
    for threshold in THRESHOLDS_S:
        figures[f"later_than_{threshold * 1e3:g}_ms"] = int((lateness > threshold).sum())
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=60.0, help="s of wall time")
    parser.add_argument("--period", type=float, default=0.01, help="s between wake-ups")
    args = parser.parse_args()
    print(json.dumps(measure(args.duration, args.period)))
    return 0


if __name__ == "__main__":
    sys.exit(main())

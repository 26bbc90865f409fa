"""Thruster faults on realistic.ssd: detection time, isolation and false alarms of the
thruster monitor, and the error after the fault with and without reconfiguration, over seeds.

    python -m subjugator.studies.thruster_faults [--seeds 20] [--out results/thruster_faults]
        [--workers 2]

Per seed (plant.seed, which draws the plant's and the sensors' noise):

* ``fault_free``: realistic_fdi.ssd for 300 s with no fault: any detection is a false alarm;
* ``reconfigured``: realistic_fdi.ssd with the front heave motor (motor 5, f_zF) dead from
  60 s: the monitor's detection time and isolated motor, and the SMC allocating by the QP
  within the monitor's effectiveness estimates, with the fault priorities once the motor
  is declared failed (qp_allocation.FAULT_PRIORITY_WEIGHTS: depth, then surge and sway,
  the attitude last);
* ``reconfigured_heading_first``: the same with the healthy priorities kept after the
  decision (HEADING_FIRST: heading before surge);
* ``bank_alone``: the same as ``reconfigured`` with the monitor's response test off
  (monitor.response_test = 0): what the residual bank alone detects, and when;
* ``unaware``: realistic_faults.ssd with the same fault: the shipped controller (pairs
  allocation), which knows nothing of the fault.

Five runs per seed, then.

The error after the fault is the RMS of the true 3-D position error over 120-180 s (the
"re-settled" window; the fault is at 60 s) and the largest |pitch| there.  Means come with
95 % percentile-bootstrap intervals; the share detected within 2 s with its Wilson 95 %
interval.  Writes ``summary.md`` and ``summary.json``.
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from subjugator.paths import REPO

from subjugator.fmus.controller.qp_allocation import PRIORITY_WEIGHTS
from subjugator.fmus.estimator.thruster_monitor import RESIDUAL_BANK, RESPONSE_TEST, UNDECIDED

from .inference import bootstrap_ci
from .seed_study import run_jobs, shown, write_summary

FAULT = {"faults.fault_kind": 3, "faults.fault_motor": 5, "faults.fault_time": 60.0}
FAULT_TIME = 60.0
SETTLED = (120.0, 180.0)
DETECTION_LIMIT = 2.0
#: monitor.detected_by's values, named.
DETECTED_BY = {UNDECIDED: "none", RESIDUAL_BANK: "residual bank", RESPONSE_TEST: "response test"}
#: The QP's priorities after a declared fault kept as before it (controller.qp_fault_weight_<dof>
#: = the healthy qp_allocation.PRIORITY_WEIGHTS, heading before surge): what the switch to
#: FAULT_PRIORITY_WEIGHTS buys.  (Those were chosen among eight sets on the fault at 90 s,
#: seeds 100-104: 0.137 m mean against 0.162 m with heading at 10 and 0.228 m with every
#: translation at 1, the others 0.138-0.164 m.)
HEADING_FIRST = {f"controller.qp_fault_weight_{d}": w for d, w in zip("uvwpqr", PRIORITY_WEIGHTS)}
CASES = {"fault_free": ("realistic_fdi", {}, 300.0), "reconfigured": ("realistic_fdi", FAULT, SETTLED[1]),
         "reconfigured_heading_first": ("realistic_fdi", {**FAULT, **HEADING_FIRST}, SETTLED[1]),
         "bank_alone": ("realistic_fdi", {**FAULT, "monitor.response_test": 0}, SETTLED[1]),
         "unaware": ("realistic_faults", FAULT, SETTLED[1])}


def _run(job: tuple[str, int]) -> dict:
    """One run's record: (case, seed)."""
    from subjugator import api

    case, seed = job
    system, fault, stop = CASES[case]
    run = api.simulate(system, parameters={**fault, "plant.seed": seed}, stop_time=stop)
    if not run.ok:
        return {"case": case, "seed": seed, "error": str(run.result.error)}
    t = np.asarray(run["time"])
    error = np.sqrt(sum((np.asarray(run[f"plant.{a}"]) - np.asarray(run[f"guidance.{a}_d"])) ** 2 for a in "xyz"))
    window = (t >= SETTLED[0]) & (t <= SETTLED[1])
    record = {"case": case, "seed": seed,
              "rms_error_m": float(np.sqrt(np.mean(error[window] ** 2))) if case != "fault_free" else None,
              "max_pitch_deg": float(np.degrees(np.max(np.abs(np.asarray(run["plant.pitch"])[window]))))}
    if "monitor.fault_detected" in run.result.columns:
        detected = np.asarray(run["monitor.fault_detected"]) > 0
        record["detected"] = bool(detected.any())
        record["detection_time_s"] = float(t[np.argmax(detected)]) if detected.any() else None
        record["isolated_motor"] = int(np.asarray(run["monitor.fault_motor"])[-1])
        record["detected_by"] = DETECTED_BY[int(np.asarray(run["monitor.detected_by"])[-1])]
    return record


def wilson(successes: int, trials: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson's 95 % interval of a proportion."""
    if trials == 0:
        return (math.nan, math.nan)
    p = successes / trials
    centre = (p + z * z / (2 * trials)) / (1 + z * z / trials)
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / (1 + z * z / trials)
    return (max(0.0, centre - half), min(1.0, centre + half))


def detections(runs: list[dict]) -> tuple[dict, list[float]]:
    """Of faulted runs: how many detected the fault, isolated the faulty motor, and both
    within DETECTION_LIMIT; and the detection delays, s."""
    motor = FAULT["faults.fault_motor"]
    delays = [r["detection_time_s"] - FAULT_TIME for r in runs if r.get("detected")]
    within = sum(1 for r in runs if r.get("detected") and r["detection_time_s"] - FAULT_TIME <= DETECTION_LIMIT
                 and r["isolated_motor"] == motor)
    return {"detected": len(delays), "isolated_correctly": sum(1 for r in runs if r.get("isolated_motor") == motor),
            "within_limit": within}, delays


def summarise(rows: list[dict]) -> dict:
    """The figures the README quotes."""
    ok = [r for r in rows if "error" not in r]
    free = [r for r in ok if r["case"] == "fault_free"]
    faulted = [r for r in ok if r["case"] == "reconfigured"]
    counts, delays = detections(faulted)
    false_alarms = sum(1 for r in free if r.get("detected"))
    summary = {"failed_runs": len(rows) - len(ok), "false_alarms": false_alarms, "fault_free_runs": len(free),
               "faulted_runs": len(faulted), **counts,
               "within_limit_ci": wilson(counts["within_limit"], len(faulted)),
               "false_alarm_ci": wilson(false_alarms, len(free)),
               "detected_by": {DETECTED_BY[test]: sum(1 for r in faulted if r.get("detected_by") == DETECTED_BY[test])
                               for test in (RESIDUAL_BANK, RESPONSE_TEST)}}
    if delays:
        summary.update({"delay_mean_s": float(np.mean(delays)), "delay_ci": bootstrap_ci(delays),
                        "delay_median_s": float(np.median(delays)), "delay_p95_s": float(np.percentile(delays, 95)),
                        "delay_max_s": float(np.max(delays))})
    alone = [r for r in ok if r["case"] == "bank_alone"]
    if alone:
        counts, delays = detections(alone)
        summary["bank_alone"] = {"runs": len(alone), **counts,
                                 "delay_median_s": float(np.median(delays)) if delays else None,
                                 "delay_max_s": float(np.max(delays)) if delays else None}
    for case in ("reconfigured", "reconfigured_heading_first", "unaware"):
        values = [r["rms_error_m"] for r in ok if r["case"] == case]
        pitch = [r["max_pitch_deg"] for r in ok if r["case"] == case]
        if values:
            summary[case] = {"rms_mean_m": float(np.mean(values)), "rms_ci": bootstrap_ci(values),
                             "rms_max_m": float(np.max(values)), "within_0_3_m": sum(v <= 0.3 for v in values),
                             "pitch_mean_deg": float(np.mean(pitch)), "runs": len(values)}
    return summary


def markdown(summary: dict, command: str, seeds: int) -> str:
    s = summary
    lines = ["# Thruster faults: detection, isolation, reconfiguration", "", "Made by", "", f"    {command}", "",
             f"(`orchestration/studies/thruster_faults.py`; its docstring says what runs).  {seeds} seeds.  "
             f"Failed runs: {s['failed_runs']}.", "",
             "| measure | value |", "|---|---|",
             f"| false alarms in {s['fault_free_runs']} fault-free 300 s runs | {s['false_alarms']} "
             f"(95 % CI of the rate per run [{s['false_alarm_ci'][0]:.3f}, {s['false_alarm_ci'][1]:.3f}]) |",
             f"| front heave motor dead at 60 s: detected | {s['detected']} of {s['faulted_runs']} |",
             f"| isolated as motor 5 (f_zF) | {s['isolated_correctly']} of {s['faulted_runs']} |",
             f"| detected and isolated within {DETECTION_LIMIT:g} s | {s['within_limit']} of {s['faulted_runs']} "
             f"(95 % CI [{s['within_limit_ci'][0]:.2f}, {s['within_limit_ci'][1]:.2f}]) |"]
    lines.append(f"| decided by the residual bank, by the response test | {s['detected_by']['residual bank']}, "
                 f"{s['detected_by']['response test']} |")
    if "delay_mean_s" in s:
        lines.append(f"| detection delay: mean [95 % CI], median, 95th percentile, max (s) | "
                     f"{s['delay_mean_s']:.2f} [{s['delay_ci'][0]:.2f}, {s['delay_ci'][1]:.2f}], "
                     f"{s['delay_median_s']:.2f}, {s['delay_p95_s']:.2f}, {s['delay_max_s']:.2f} |")
    if "bank_alone" in s:
        b = s["bank_alone"]
        delays = (f"delay median {b['delay_median_s']:.2f} s, max {b['delay_max_s']:.2f} s"
                  if b["delay_median_s"] is not None else "no delay")
        lines.append(f"| the residual bank alone (response test off): detected, isolated, within "
                     f"{DETECTION_LIMIT:g} s | {b['detected']}, {b['isolated_correctly']}, {b['within_limit']} of "
                     f"{b['runs']}; {delays} |")
    for case, label in (("reconfigured", "QP within the monitor's effectiveness, fault priorities "
                                         "(realistic_fdi.ssd)"),
                        ("reconfigured_heading_first", "the same, the healthy priorities kept"),
                        ("unaware", "pairs, no monitor (realistic_faults.ssd)")):
        if case in s:
            c = s[case]
            lines.append(f"| true error RMS 120-180 s, {label}: mean [95 % CI], max; runs within 0.3 m; "
                         f"mean max pitch | {c['rms_mean_m']:.3f} [{c['rms_ci'][0]:.3f}, {c['rms_ci'][1]:.3f}] m, "
                         f"{c['rms_max_m']:.3f} m; {c['within_0_3_m']} of {c['runs']}; {c['pitch_mean_deg']:.0f} deg |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--out", type=Path, default=REPO / "results" / "thruster_faults")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    jobs = [(case, seed) for seed in range(args.seeds) for case in CASES]
    rows = run_jobs(_run, jobs, args.workers)
    summary = summarise(rows)
    command = f"python -m subjugator.studies.thruster_faults --seeds {args.seeds} --out {shown(args.out)}"
    write_summary(args.out, rows, summary, markdown(summary, command, args.seeds))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

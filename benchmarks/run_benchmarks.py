"""`make bench`: time the co-simulation against its targets; write results/benchmarks/.

    python -m benchmarks.run_benchmarks [--out results/benchmarks] [--repeats 3]
        [--setup-repeats 5] [--sweep-runs 24] [--no-sweep] [--fmu-dir DIR]

Every measurement runs in a fresh process (benchmarks/worker.py).  The
full-scenario runs alternate master and in-process, so that both see the
same machine load; their ratio is taken pair by pair.  The figures, the
performance targets and whether each is met go to results.json and report.md
(README.md beside them is the hand-written account of the results).
"""
from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
from pathlib import Path
from statistics import median

from subjugator.paths import REPO
from subjugator.reports.files import write_json

from . import scale
from .machine import describe

#: The performance targets on a 2-core machine.
TARGET_FULL_RUN_S = 3.0
TARGET_RATIO = 1.3
TARGET_SETUP_S = 1.0


def _worker(mode: str, fmu_dir: str | None, stop_time: float | None = None) -> dict:
    command = [sys.executable, "-m", "benchmarks.worker", mode]
    if fmu_dir:
        command += ["--fmu-dir", fmu_dir]
    if stop_time is not None and mode != "setup":
        command += ["--stop-time", str(stop_time)]
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}): {done.stderr.strip()[-2000:]}")
    result = json.loads(lines[-1])
    if not result.get("ok"):
        raise RuntimeError(f"{mode}: the run failed: {result.get('error')}")
    return result


def _kernel_backends() -> list[str]:
    """How the model kernels run here: compiled twins or their Python sources (fmus/common/compiled.py)."""
    from subjugator.fmus.common.compiled import describe as describe_kernel
    from subjugator.fmus.common.kinematics import rigid_body_kernel
    from subjugator.fmus.controller.sliding_mode import sliding_law_kernel
    from subjugator.fmus.estimator.kalman import kalman_flow_kernel
    return [describe_kernel(k) for k in (rigid_body_kernel, kalman_flow_kernel, sliding_law_kernel)]


def _verdict(value: float, target: float) -> dict:
    return {"value": value, "target": target, "met": value <= target,
            "factor_over_target": value / target, "excess": value - target}


def measure(args: argparse.Namespace) -> dict:
    fmu_dir, stop = args.fmu_dir, args.stop_time
    results: dict = {"machine_at_start": describe(), "kernels": _kernel_backends()}
    print("setup (load, instantiate, initialise) ...", flush=True)
    setups = [_worker("setup", fmu_dir)["setup_s"] for _ in range(args.setup_repeats)]
    results["setup"] = {"runs_s": setups, "median_s": median(setups)}

    print("timed runs (per-FMU doStep, transfers) ...", flush=True)
    results["master_timed"] = _worker("master-timed", fmu_dir, stop)
    results["inprocess_timed"] = _worker("inprocess-timed", None, stop)

    print(f"{args.repeats} pairs of full runs, master and in-process ...", flush=True)
    pairs = []
    for k in range(args.repeats):
        first, second = ("master", "inprocess") if k % 2 == 0 else ("inprocess", "master")
        run = {first: _worker(first, fmu_dir if first == "master" else None, stop),
               second: _worker(second, fmu_dir if second == "master" else None, stop)}
        run["ratio"] = run["master"]["wall_s"] / run["inprocess"]["wall_s"]
        run["ratio_cpu"] = run["master"]["cpu_s"] / run["inprocess"]["cpu_s"]
        pairs.append(run)
        print(f"  master {run['master']['wall_s']:.2f} s, in-process {run['inprocess']['wall_s']:.2f} s, "
              f"ratio {run['ratio']:.3f} (CPU {run['ratio_cpu']:.3f})", flush=True)
    results["full_runs"] = {
        "pairs": pairs,
        "master_median_s": median(p["master"]["wall_s"] for p in pairs),
        "master_cpu_median_s": median(p["master"]["cpu_s"] for p in pairs),
        "inprocess_median_s": median(p["inprocess"]["wall_s"] for p in pairs),
        "inprocess_cpu_median_s": median(p["inprocess"]["cpu_s"] for p in pairs),
        "ratio_median": median(p["ratio"] for p in pairs),
        "ratio_cpu_median": median(p["ratio_cpu"] for p in pairs),
    }

    print("scale: floor, one whole run, sweep throughput ...", flush=True)
    results["scale"] = scale.measure(args.sweep_runs, 2, with_sweeps=not args.no_sweep, stop_time=stop)
    results["machine_at_end"] = describe()
    full = results["full_runs"]
    results["targets"] = {
        "full_run_s": _verdict(full["master_median_s"], TARGET_FULL_RUN_S),
        "ratio": _verdict(full["ratio_median"], TARGET_RATIO),
        "setup_s": _verdict(results["setup"]["median_s"], TARGET_SETUP_S),
    }
    return results


def _baseline_summary(baseline: dict) -> dict:
    """The headline figures of an earlier results.json, for the before/after table."""
    return {"label": baseline.get("label"), "command": baseline.get("command"),
            "full_run_s": baseline["full_runs"]["master_median_s"],
            "full_run_cpu_s": baseline["full_runs"]["master_cpu_median_s"],
            "inprocess_s": baseline["full_runs"]["inprocess_median_s"],
            "inprocess_cpu_s": baseline["full_runs"]["inprocess_cpu_median_s"],
            "setup_s": baseline["setup"]["median_s"],
            "do_step_median_us": baseline["master_timed"]["do_step_median_us"],
            "transfer_median_us_per_step": baseline["master_timed"]["transfer_median_us_per_step"],
            "loop_minus_do_steps_us_per_step": baseline["master_timed"]["loop_minus_do_steps_us_per_step"],
            "load_average_at_start": baseline["machine_at_start"]["load_average_1_5_15_min"]}


def _baseline_lines(results: dict) -> list[str]:
    b = results.get("baseline")
    if not b:
        return []
    full, mt = results["full_runs"], results["master_timed"]
    rows = [("full run through the master, wall (s)", b["full_run_s"], full["master_median_s"]),
            ("full run through the master, CPU (s)", b["full_run_cpu_s"], full["master_cpu_median_s"]),
            ("same models in one process, CPU (s)", b["inprocess_cpu_s"], full["inprocess_cpu_median_s"]),
            ("load + instantiate + initialise (s)", b["setup_s"], results["setup"]["median_s"])]
    rows += [(f"{n} fmi2DoStep (us)", b["do_step_median_us"][n], v) for n, v in mt["do_step_median_us"].items()]
    rows += [("transfers per step (us)", b["transfer_median_us_per_step"], mt["transfer_median_us_per_step"]),
             ("master loop beyond the doSteps, per step (us)", b["loop_minus_do_steps_us_per_step"],
              mt["loop_minus_do_steps_us_per_step"])]
    lines = ["", "## Before and after", "",
             f"Before: {b['label'] or b['path']} (`{b['command']}`, load average at its start "
             f"{', '.join(f'{x:.2f}' for x in b['load_average_at_start'])}).", "",
             "| figure | before | now | now / before |", "|---|---|---|---|"]
    lines += [f"| {name} | {old:.3g} | {new:.3g} | {new / old:.2f} |" for name, old, new in rows]
    return lines


def _met(verdict: dict, unit: str) -> str:
    if verdict["met"]:
        return f"met ({verdict['target'] - verdict['value']:.3g}{unit} to spare)"
    return f"**not met**: {verdict['factor_over_target']:.2f} x the target ({verdict['excess']:.3g}{unit} over)"


def write_readme(results: dict, out: Path, command: str) -> None:
    steps = results["master_timed"]["steps"]
    model_us = sum(results["inprocess_timed"]["do_step_median_us"].values())
    lines = (_head_lines(results, command) + _target_lines(results) + _step_lines(results)
             + scale.readme_lines(results.get("scale")) + _baseline_lines(results) + _what_it_would_take(results, steps, model_us))
    (out / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")


def _head_lines(results: dict, command: str) -> list[str]:
    m0, m1 = results["machine_at_start"], results["machine_at_end"]
    return [
        "# Benchmarks",
        "",
        f"Measured by `{command}` (`make bench` runs it with `--out results/benchmarks --baseline "
        "results/benchmarks/before/results.json`); the raw numbers are in `results.json`.",
        *([f"Measured: {results['label']}."] if results.get("label") else []),
        "Each figure is a median over fresh processes (benchmarks/worker.py).  How much the "
        "optimisations change the results: ACCURACY.md.",
        *([] if results.get("stop_time") is None else
          ["", f"**Quick check only: runs of {results['stop_time']} s, not the 300 s scenario of the targets.**"]),
        "",
        "## Machine",
        "",
        f"- CPU: {m0['cpu_model']}, {m0['logical_cores']} logical cores; {m0['platform']}",
        f"- Python {m0['python']}, numpy {m0['numpy']}, fmpy {m0['fmpy']}, pythonfmu {m0['pythonfmu']}",
        *([f"- model kernels (fmus/common/compiled.py; the FMUs carry twins of the same sources): "
           f"{'; '.join(results['kernels'])}"] if results.get("kernels") else []),
        f"- load average (1, 5, 15 min) at start {', '.join(f'{x:.2f}' for x in m0['load_average_1_5_15_min'])}; "
        f"at end {', '.join(f'{x:.2f}' for x in m1['load_average_1_5_15_min'])}.  A load above the core count "
        "means other processes shared the CPU and the wall times are longer than on an idle machine; "
        "the CPU times below are less affected.",
        "",
    ]


def _target_lines(results: dict) -> list[str]:
    full, setup, targets = results["full_runs"], results["setup"], results["targets"]
    return [
        "## Targets",
        "",
        "| figure | measured | target | verdict |",
        "|---|---|---|---|",
        f"| full 300 s scenario through the fmpy master, wall | {full['master_median_s']:.2f} s "
        f"(CPU {full['master_cpu_median_s']:.2f} s) | <= {TARGET_FULL_RUN_S} s | {_met(targets['full_run_s'], ' s')} |",
        f"| co-simulation / same models in one process, same run | {full['ratio_median']:.3f} "
        f"(CPU time: {full['ratio_cpu_median']:.3f}) | <= {TARGET_RATIO} | "
        f"{_met(targets['ratio'], '')} |",
        f"| load + instantiate + initialise the whole system | {setup['median_s']:.3f} s | <= {TARGET_SETUP_S} s | "
        f"{_met(targets['setup_s'], ' s')} |",
        "",
        f"Full runs ({len(full['pairs'])} pairs, master and in-process alternating): master "
        + ", ".join(f"{p['master']['wall_s']:.2f}" for p in full["pairs"])
        + " s; in-process " + ", ".join(f"{p['inprocess']['wall_s']:.2f}" for p in full["pairs"])
        + f" s (median {full['inprocess_median_s']:.2f} s, CPU {full['inprocess_cpu_median_s']:.2f} s); "
        "ratios " + ", ".join(f"{p['ratio']:.3f}" for p in full["pairs"])
        + "; CPU-time ratios " + ", ".join(f"{p['ratio_cpu']:.3f}" for p in full["pairs"])
        + ".  The CPU time of a run is that of its process from the start of run() to its end "
        "(time.process_time), so it leaves out time the process spent waiting for a core.",
        f"Set-up runs: {', '.join(f'{s:.3f}' for s in setup['runs_s'])} s (from reading the system file to the "
        "first step: unzip, load the four binaries, instantiate, set the parameters, initialise, wire).",
        "",
    ]


def _step_lines(results: dict) -> list[str]:
    mt, it = results["master_timed"], results["inprocess_timed"]
    lines = [
        f"## Per step ({mt['steps']} steps of 10 ms, medians, microseconds)",
        "",
        "| | through fmpy (fmi2DoStep) | in one process (do_step) | FMI cost |",
        "|---|---|---|---|",
    ]
    for name, value in mt["do_step_median_us"].items():
        direct = it["do_step_median_us"][name]
        lines.append(f"| {name} doStep | {value:.1f} | {direct:.1f} | {value - direct:.1f} |")
    lines += [
        f"| transfers between the FMUs (get/set of every connected value) | {mt['transfer_median_us_per_step']:.1f} "
        f"| {it['transfer_median_us_per_step']:.1f} | {mt['transfer_median_us_per_step'] - it['transfer_median_us_per_step']:.1f} |",
        f"| recording the row | {mt['record_median_us_per_step']:.1f} | {it['record_median_us_per_step']:.1f} | |",
        f"| everything but the doSteps (loop time / steps - doSteps) | {mt['loop_minus_do_steps_us_per_step']:.1f} "
        f"| {it['loop_minus_do_steps_us_per_step']:.1f} | |",
        "",
        "These come from one timed run each (`python -m benchmarks.worker master-timed`, `... inprocess-timed`), "
        "a timer around every doStep and transfer (orchestration/engine/timing.py); the timers add about "
        "0.1 us per call.",
        "",
    ]
    return lines


def _what_it_would_take(results: dict, steps: int, model_us: float) -> list[str]:
    """For each unmet target, what the measurements say it would take."""
    targets, full = results["targets"], results["full_runs"]
    fmi_cpu_us = 1e6 * (full["master_cpu_median_s"] - full["inprocess_cpu_median_s"]) / steps
    inprocess_cpu_us = 1e6 * full["inprocess_cpu_median_s"] / steps
    budget_us = 1e6 * TARGET_FULL_RUN_S / steps
    # Both targets hold together only if the FMI cost F per step fits
    # F <= (TARGET_RATIO - 1) * in-process and in-process + F <= budget.
    joint_fmi_us = budget_us * (TARGET_RATIO - 1.0) / TARGET_RATIO
    lines = []
    if not targets["full_run_s"]["met"]:
        lines += [
            "", "## What the unmet full-run target would take", "",
            f"{TARGET_FULL_RUN_S} s for {steps} steps is a budget of {budget_us:.0f} us per step for all four "
            f"models, the FMI calls and the recording together.  The models alone, stepped in one process "
            f"with no FMI at all, take {model_us:.0f} us per step (the in-process medians above) and the FMI "
            f"boundary {fmi_cpu_us:.0f} us more (master minus in-process CPU time).",
        ]
    if not targets["ratio"]["met"]:
        lines += [
            "", "## What the unmet ratio target would take", "",
            f"In CPU time the FMI boundary costs {fmi_cpu_us:.0f} us per step (master minus in-process CPU "
            f"time over {steps} steps), against {inprocess_cpu_us:.0f} us per step for everything else "
            "(the models, compiled, and the in-process loop's own copying).  That boundary is 12 FMI calls "
            "per step (4 fmi2DoStep, 4 fmi2GetReal, 3 fmi2SetReal, and fmi2GetInteger of the plant's "
            "sample counters, which the master records), each a ctypes call into the project's FMI "
            "wrapper (orchestration/build/native/fmi2_python.cpp), which takes the GIL, hands the slave a "
            "cached list of value references, calls its method (found once, at instantiation) and "
            "converts the values; the master passes preallocated buffers and the slaves answer from "
            "cached slices.  The ratio also rises as the models get faster, the boundary staying as it is.",
            "",
            f"The two time targets fit together only if the FMI cost is at most {joint_fmi_us:.0f} us per "
            f"step: the ratio asks for FMI <= {TARGET_RATIO - 1:.1f} x in-process, the full run for "
            f"in-process + FMI <= {budget_us:.0f} us.  With {fmi_cpu_us:.0f} us the ratio would be met "
            f"only by models of at least {fmi_cpu_us / (TARGET_RATIO - 1.0):.0f} us per step, i.e. by "
            f"models slower than these, and then the full run would take at least "
            f"{steps * fmi_cpu_us / (TARGET_RATIO - 1.0) * TARGET_RATIO / 1e6:.1f} s.  What it would take "
            "is fewer or cheaper crossings: keeping the GIL across the call (ctypes.PyDLL; no measurable "
            "gain on a full run when tried, and it would stall other Python threads, a Dask worker's "
            "among them, during a C FMU's call), or C FMUs.  The wall-time ratio also moves with the "
            "machine's load: a process that waits for a core is charged for it in wall time, and the "
            "master's process is the longer-lived one.",
        ]
    sweeps = results.get("scale", {}).get("sweeps")
    if sweeps:
        gain = sweeps["local_2_runs_per_minute"] / sweeps["local_1"]["runs_per_minute"]
        load = results["machine_at_start"]["load_average_1_5_15_min"][0]
        shared = (", so other processes held part of the cores" if load > results["machine_at_start"]
                  ["logical_cores"] - 0.5 else "")
        lines += ["", f"The sweep gains {gain:.2f} x from 2 workers over one (load average {load:.1f} at the "
                  f"start{shared})."]
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default=str(REPO / "results" / "benchmarks"))
    parser.add_argument("--repeats", type=int, default=5, help="pairs of full runs (master, in-process)")
    parser.add_argument("--setup-repeats", type=int, default=5)
    parser.add_argument("--sweep-runs", type=int, default=24, help="full runs per 2-worker sweep measurement")
    parser.add_argument("--no-sweep", action="store_true")
    parser.add_argument("--label", default=None, help="what was measured (e.g. the commit), kept in results.json")
    parser.add_argument("--baseline", default=None,
                        help="results.json of an earlier measurement to compare with in report.md")
    parser.add_argument("--stop-time", type=float, default=None,
                        help="shorter runs for a quick check (the targets are for the default 300 s)")
    parser.add_argument("--fmu-dir", default=None,
                        help="take the four FMUs from here (default: build/fmus via systems/paper.ssd)")
    parser.add_argument("--readme-only", action="store_true",
                        help="measure nothing: rewrite report.md from OUT/results.json (and --baseline)")
    args = parser.parse_args(argv)
    command = "python -m benchmarks.run_benchmarks " + " ".join(shlex.quote(a) for a in (argv or sys.argv[1:]))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.readme_only:
        results = json.loads((out / "results.json").read_text())
        if args.baseline:
            results["baseline"] = {"path": args.baseline,
                                   **_baseline_summary(json.loads(Path(args.baseline).read_text()))}
            write_json(results, out / "results.json")
        write_readme(results, out, results["command"])
        return 0
    results = measure(args)
    results["command"] = command.strip()
    results["stop_time"] = args.stop_time
    results["label"] = args.label
    if args.baseline:
        results["baseline"] = {"path": args.baseline, **_baseline_summary(json.loads(Path(args.baseline).read_text()))}
    write_json(results, out / "results.json")
    write_readme(results, out, command.strip())
    print(f"{out / 'report.md'}")
    for key, verdict in results["targets"].items():
        print(f"  {key}: {verdict['value']:.3f} (target {verdict['target']}) {'met' if verdict['met'] else 'NOT met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

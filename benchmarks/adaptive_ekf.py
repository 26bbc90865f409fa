"""Cost of the adaptive EKF: CPU time of one estimator step, and a 300 s run.

    python -m benchmarks.adaptive_ekf [--steps 3000] [--runs 7] [--out results/benchmarks/adaptive_ekf.json]

1. The estimator alone, in this process, on the same recorded inputs (the first
   ``--steps`` steps of systems/realistic.ssd: the dive and the circle, the multi-rate
   counters, dropouts and DVL outages of the realistic plant): CPU time per
   step of the filter's ``step`` (kernel plus its numpy layer) and of the FMU class's
   ``do_step`` (plus reading the inputs and publishing ~130 outputs), for each preset of
   SubjugatorAdaptiveEKF and for the paper's SubjugatorEKF.  Kernels compiled
   (SUBJUGATOR_KERNELS=pythran: a missing twin is an error, not a slow figure).
2. Whole runs under the master, each in a fresh process: systems/paper.ssd and
   systems/realistic.ssd, 300 s, ``--runs`` of each alternated, wall and CPU time;
   the target is realistic <= 1.5 x paper (wall).
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from statistics import median

import numpy as np

from subjugator.paths import REPO

#: A 300 s realistic run within this factor of the paper run's wall time.
TARGET_RATIO = 1.5
#: The components of systems/paper.ssd; the realistic system's others are its sensor FMUs.
PAPER_COMPONENTS = ("guidance", "controller", "plant", "estimator")


def record_inputs(steps: int) -> dict[str, np.ndarray]:
    """The estimator's inputs over ``steps`` steps of systems/realistic.ssd (in-process):
    the replayed inputs of every estimator timed here."""
    from subjugator.engine.inprocess import InProcessSimulation
    from subjugator.project_fmus import project_model_class
    from subjugator.ssp import read_ssd
    result = InProcessSimulation(read_ssd(REPO / "systems" / "realistic.ssd"), stop_time=0.01 * steps,
                                 model_classes=project_model_class).run()
    if not result.ok:
        raise RuntimeError(f"recording the inputs failed: {result.error}")
    from subjugator.fmus.common.measurement import COUNTER_NAMES, DVL_NAMES, MEASUREMENT_NAMES
    from subjugator.fmus.common.vehicle import MOTOR_NAMES

    def take(names, source: str) -> np.ndarray:
        return np.column_stack([result.column(f"{source}.{n}") for n in names])[1:]

    return {"forces": take(MOTOR_NAMES, "controller"), "measurement": take(MEASUREMENT_NAMES, "plant"),
            "dvl": take(DVL_NAMES, "plant"), "counts": take(COUNTER_NAMES, "plant").astype(np.int64),
            "valid": take(("dvl_valid",), "plant").astype(np.int64)}


def time_slave(cls, integer: dict, inputs: dict, use_dvl: bool) -> dict:
    """CPU time per step of ``cls``'s do_step on the recorded inputs."""
    slave = cls(instance_name="bench")
    for name, value in integer.items():
        setattr(slave, name, value)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    ports = slave.ports
    counted = 0 if ports.counts is None else len(ports.counts.get())    # the paper EKF: no DVL counter
    steps = len(inputs["forces"])
    rows = [(inputs["forces"][k], inputs["measurement"][k], inputs["dvl"][k], inputs["counts"][k, :counted].tolist(),
             [int(inputs["valid"][k, 0]) if use_dvl else 0]) for k in range(steps)]
    start = time.process_time()
    for forces, measurement, dvl, counts, valid in rows:
        ports.forces.set(forces)
        ports.measurements.set(measurement)
        if counted:
            ports.counts.set(counts)
        if ports.dvl is not None:
            ports.dvl.set(dvl)
            ports.dvl_valid.set(valid)
        if not slave.do_step(0.0, 0.01):
            raise RuntimeError(f"{cls.__name__} {integer}: a step failed")
    return {"do_step_us": 1e6 * (time.process_time() - start) / steps}


def _filter_step(preset: int, inputs: dict, use_dvl: bool) -> tuple[float, int]:
    """CPU time per step of AdaptiveEKF.step alone (kernel + numpy layer), same inputs."""
    from subjugator.fmus.common.measurement import GROUP_NAMES, MEASURED_STATES, NOISE_STD
    from subjugator.fmus.common.vehicle import NOMINAL
    from subjugator.fmus.estimator.adaptive_kalman import GROUP_ROWS, AdaptiveEKF
    from subjugator.fmus.estimator.adaptive_presets import PRESETS
    ekf = AdaptiveEKF(PRESETS[preset], NOMINAL, np.array([NOISE_STD[n] for n in MEASURED_STATES]), 0.01,
                      np.zeros(12), np.array((0.01,) * 6 + (0.1,) * 3 + (0.02,) * 3))
    counts = inputs["counts"]
    records = []
    for k in range(len(counts)):
        new = [i for i in range(len(GROUP_NAMES)) if k == 0 or counts[k, i] != counts[k - 1, i]]
        if not (use_dvl and inputs["valid"][k, 0] == 1):
            new = [i for i in new if GROUP_NAMES[i] != "dvl"]
        fuse = np.zeros(11, dtype=bool)      # step() takes the mask of the rows to fuse
        for i in new:
            fuse[list(GROUP_ROWS[GROUP_NAMES[i]])] = True
        records.append((inputs["forces"][k], np.concatenate([inputs["measurement"][k], inputs["dvl"][k]]), fuse))
    start = time.process_time()
    for forces, z, rows in records:
        ekf.step(forces, z, ekf.rows(rows), 0.01)
    return 1e6 * (time.process_time() - start) / len(records), ekf.n


def measure_steps(steps: int) -> dict:
    os.environ.setdefault("SUBJUGATOR_KERNELS", "pythran")
    from subjugator.fmus.estimator.adaptive_ekf_fmu import PRESET_NAMES, SubjugatorAdaptiveEKF
    from subjugator.fmus.estimator.ekf_fmu import SubjugatorEKF
    inputs = record_inputs(steps)
    out = {"paper_ekf": time_slave(SubjugatorEKF, {}, inputs, False)}
    for preset, name in enumerate(PRESET_NAMES):
        use_dvl = preset > 0
        row = time_slave(SubjugatorAdaptiveEKF, {"preset": preset}, inputs, use_dvl)
        row["filter_step_us"], row["states"] = _filter_step(preset, inputs, use_dvl)
        out[f"adaptive_{name}"] = row
    return out


def _run(system: str, stop_time: float, mode: str = "master") -> dict:
    command = [sys.executable, "-m", "benchmarks.worker", mode, "--system", system,
               "--stop-time", str(stop_time)]
    done = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        raise RuntimeError(f"{' '.join(command)} failed: {done.stderr.strip()[-1500:]}")
    return json.loads(lines[-1])


def measure_runs(runs: int, stop_time: float) -> dict:
    pairs = []
    for k in range(runs):
        order = ("paper", "realistic") if k % 2 == 0 else ("realistic", "paper")
        pair = {name: _run(f"systems/{name}.ssd", stop_time) for name in order}
        pair["ratio"] = pair["realistic"]["wall_s"] / pair["paper"]["wall_s"]
        pair["ratio_cpu"] = pair["realistic"]["cpu_s"] / pair["paper"]["cpu_s"]
        print(f"  paper {pair['paper']['wall_s']:.2f} s, realistic {pair['realistic']['wall_s']:.2f} s, "
              f"ratio {pair['ratio']:.2f} (CPU {pair['ratio_cpu']:.2f})", flush=True)
        pairs.append(pair)
    ratio = median(p["ratio"] for p in pairs)
    return {"pairs": pairs, "paper_wall_median_s": median(p["paper"]["wall_s"] for p in pairs),
            "realistic_wall_median_s": median(p["realistic"]["wall_s"] for p in pairs),
            "ratio_median": ratio, "ratio_cpu_median": median(p["ratio_cpu"] for p in pairs),
            "target_ratio": TARGET_RATIO, "met": ratio <= TARGET_RATIO}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--runs", type=int, default=7)
    parser.add_argument("--stop-time", type=float, default=300.0)
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks/adaptive_ekf.json"))
    args = parser.parse_args(argv)
    from .machine import describe
    results = {"machine_at_start": describe(), "steps": measure_steps(args.steps)}
    for name, row in results["steps"].items():
        print(f"{name}: " + ", ".join(f"{k} {v:.1f}" for k, v in row.items() if isinstance(v, float)), flush=True)
    if args.runs:
        results["runs"] = measure_runs(args.runs, args.stop_time)
        results["timed"] = {name: _run(f"systems/{name}.ssd", 100.0, "master-timed")
                            for name in ("paper", "realistic")}
    results["machine_at_end"] = describe()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    args.out.with_suffix(".md").write_text(markdown(results, " ".join(["python -m benchmarks.adaptive_ekf",
                                                                       *(argv or sys.argv[1:])])))
    return 0


def _load(machine: dict) -> str:
    return ", ".join(f"{x:.1f}" for x in machine.get("load_average_1_5_15_min", ()))


def markdown(results: dict, command: str) -> str:
    """The measured figures as a short page beside the JSON."""
    lines = ["# Cost of the adaptive EKF", "",
             f"Measured by `{command}` (`make bench-adaptive`); raw numbers in `adaptive_ekf.json`.", "",
             f"Load average (1, 5, 15 min) at start {_load(results['machine_at_start'])}, at end "
             f"{_load(results['machine_at_end'])}, on {results['machine_at_start'].get('logical_cores')} cores "
             "(a load above the cores' number lengthens the wall times; the CPU times less).", "",
             "## CPU time per estimator step (recorded systems/realistic.ssd inputs, compiled kernels)", "",
             "| estimator | states | FMU do_step [us] | filter step alone [us] |", "|---|---|---|---|"]
    for name, row in results["steps"].items():
        lines.append(f"| {name} | {row.get('states', 12)} | {row['do_step_us']:.1f} | "
                     f"{row.get('filter_step_us', float('nan')):.1f} |")
    runs = results.get("runs")
    if runs:
        lines += ["", "## 300 s runs under the master, fresh processes", "",
                  "| pair | paper wall [s] | realistic wall [s] | ratio (wall) | ratio (CPU) |", "|---|---|---|---|---|"]
        for k, pair in enumerate(runs["pairs"]):
            lines.append(f"| {k + 1} | {pair['paper']['wall_s']:.2f} | {pair['realistic']['wall_s']:.2f} | "
                         f"{pair['ratio']:.2f} | {pair['ratio_cpu']:.2f} |")
        verdict = "met" if runs["met"] else "**not met**"
        fastest = {name: min(p[name]["wall_s"] for p in runs["pairs"]) for name in ("paper", "realistic")}
        lines += ["", f"Median ratio {runs['ratio_median']:.2f} (CPU {runs['ratio_cpu_median']:.2f}) against "
                  f"the target {runs['target_ratio']}: {verdict}.  (The fastest run of each, which other load "
                  f"can only slow down: paper {fastest['paper']:.2f} s, realistic {fastest['realistic']:.2f} s, "
                  f"ratio {fastest['realistic'] / fastest['paper']:.2f}; not the target's measure.)"]
    timed = results.get("timed")
    if timed:
        lines += ["", "## Where a step's time goes (100 s runs, fmi2DoStep medians under the master, us)", "",
                  "| system | FMUs | guidance | controller | plant | sensors (sum of their FMUs) | estimator | "
                  "transfers | loop minus doSteps |", "|---|---|---|---|---|---|---|---|---|"]
        for name, run in timed.items():
            d = run["do_step_median_us"]
            sensors = {k: v for k, v in d.items() if k not in PAPER_COMPONENTS}
            shown = (f"{sum(sensors.values()):.1f} ({', '.join(f'{k} {v:.1f}' for k, v in sensors.items())})"
                     if sensors else "-")
            lines.append(f"| {name} | {len(d)} | {d['guidance']:.1f} | {d['controller']:.1f} | {d['plant']:.1f} | "
                         f"{shown} | {d['estimator']:.1f} | {run['transfer_median_us_per_step']:.1f} | "
                         f"{run['loop_minus_do_steps_us_per_step']:.1f} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())

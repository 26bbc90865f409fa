"""Cost of the adaptive EKF (issue 12): CPU time of one estimator step, and a 300 s run.

    python -m benchmarks.adaptive_ekf [--steps 3000] [--runs 3] [--out results/benchmarks/adaptive_ekf.json]

1. The estimator alone, in this process, on the same synthetic inputs (a dive and turn:
   commanded forces that vary, the realistic multi-rate counters: gyro every step,
   tilt and compass at 20 Hz, depth and heave at 10 Hz, DVL at 5 Hz): CPU time per
   step of the filter's ``step`` (kernel plus its numpy layer) and of the FMU class's
   ``do_step`` (plus reading the inputs and publishing ~130 outputs), for each preset of
   SubjugatorAdaptiveEKF and for the paper's SubjugatorEKF.  Kernels compiled
   (SUBJUGATOR_KERNELS=pythran: a missing twin is an error, not a slow figure).
2. Whole runs under the master, each in a fresh process: systems/paper.ssd and
   systems/realistic.ssd, 300 s, ``--runs`` of each alternated, wall and CPU time;
   issue 12's target is realistic <= 1.5 x paper (wall).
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

from orchestration.paths import REPO

#: Issue 12: a 300 s realistic run within this factor of the paper run's wall time.
TARGET_RATIO = 1.5
PERIODS = {"count_heave": 10, "count_gyro": 1, "count_depth": 10, "count_tilt": 5, "count_compass": 5,
           "count_dvl": 20}


def _inputs(step: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = 0.01 * step
    forces = 40.0 * np.sin(np.array([0.3, 0.31, 0.5, 0.52, 0.7, 0.69]) * t + np.arange(6))
    measurement = np.array([0.1 * np.sin(t), 0.01, -0.01, 0.06, min(4.0, 0.3 * t), 0.01, -0.01,
                            ((0.06 * t + np.pi) % (2 * np.pi)) - np.pi])
    dvl = np.array([0.35, 0.02, 0.1 * np.sin(t)])
    return forces, measurement, dvl


def time_slave(cls, integer: dict, steps: int) -> dict:
    """CPU time per step of ``cls``'s do_step and of its filter's step, on the same inputs."""
    slave = cls(instance_name="bench")
    for name, value in integer.items():
        setattr(slave, name, value)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    has_counts = hasattr(slave, "count_input")
    records = []
    for k in range(steps):
        forces, measurement, dvl = _inputs(k)
        counts = [k // PERIODS[n] for n in PERIODS]
        records.append((forces, measurement, dvl, counts))
    start = time.process_time()
    for forces, measurement, dvl, counts in records:
        slave.motor_input.set(forces)
        slave.measurement_input.set(measurement)
        if has_counts:
            slave.dvl_input.set(dvl)
            slave.count_input.set(counts)
            slave.valid_input.set([1])
        slave.do_step(0.0, 0.01)
    do_step = (time.process_time() - start) / steps
    return {"do_step_us": 1e6 * do_step}


def _filter_step(preset: int, steps: int) -> tuple[float, int]:
    """CPU time per step of AdaptiveEKF.step alone (kernel + numpy layer)."""
    from fmus.common.measurement import MEASURED_STATES, NOISE_STD
    from fmus.common.vehicle import NOMINAL
    from fmus.estimator.adaptive_kalman import GROUP_ROWS, GROUPS, PRESETS, AdaptiveEKF
    ekf = AdaptiveEKF(PRESETS[preset], NOMINAL, np.array([NOISE_STD[n] for n in MEASURED_STATES]), 0.01,
                      np.zeros(12), np.array((0.01,) * 6 + (0.1,) * 3 + (0.02,) * 3))
    periods = [PERIODS[f"count_{g}"] for g in GROUPS]
    records = []
    for k in range(steps):
        forces, measurement, dvl = _inputs(k)
        new = [i for i, p in enumerate(periods) if k % p == 0 and (preset > 0 or GROUPS[i] != "dvl")]
        rows = np.concatenate([np.array(GROUP_ROWS[GROUPS[i]]) for i in new])
        records.append((forces, np.concatenate([measurement, dvl]), rows))
    start = time.process_time()
    for forces, z, rows in records:
        ekf.step(forces, z, rows, 0.01)
    return 1e6 * (time.process_time() - start) / steps, ekf.n


def measure_steps(steps: int) -> dict:
    os.environ.setdefault("SUBJUGATOR_KERNELS", "pythran")
    from fmus.estimator.adaptive_ekf_fmu import PRESET_NAMES, SubjugatorAdaptiveEKF
    from fmus.estimator.ekf_fmu import SubjugatorEKF
    out = {"paper_ekf": time_slave(SubjugatorEKF, {}, steps)}
    for preset, name in enumerate(PRESET_NAMES):
        row = time_slave(SubjugatorAdaptiveEKF, {"preset": preset}, steps)
        row["filter_step_us"], row["states"] = _filter_step(preset, steps)
        out[f"adaptive_{name}"] = row
    return out


def _run(system: str, stop_time: float) -> dict:
    command = [sys.executable, "-m", "benchmarks.worker", "master", "--system", system,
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
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--stop-time", type=float, default=300.0)
    parser.add_argument("--out", type=Path, default=Path("results/benchmarks/adaptive_ekf.json"))
    args = parser.parse_args(argv)
    from .machine import describe
    results = {"machine_at_start": describe(), "steps": measure_steps(args.steps)}
    for name, row in results["steps"].items():
        print(f"{name}: " + ", ".join(f"{k} {v:.1f}" for k, v in row.items() if isinstance(v, float)), flush=True)
    if args.runs:
        results["runs"] = measure_runs(args.runs, args.stop_time)
    results["machine_at_end"] = describe()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

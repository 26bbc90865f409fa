"""Cost of one estimator step (predict + update), measured on identical recorded inputs.

    /work/main/.venv/bin/python bench.py     -> results/bench.json

The inputs (commanded forces, sensor outputs, sample counters, DVL) of 30 s of the
realistic closed loop are recorded once; each estimator is then stepped over them alone,
three times, and the best mean step time is kept.  Today's EKF runs on its Pythran-
compiled kernel (as in the FMU) and, in a subprocess with SUBJUGATOR_KERNELS=python, on
its numpy source, which is the like-for-like comparison with the numpy prototype.
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
STEPS = 3000


def record_inputs():
    import basepath
    import cases
    from fmus.controller.sliding_mode import ETA, LAMBDA, PHI, UNCERTAINTY_BOUND, SlidingModeController, SlidingModeGains
    from plant_effects import EffectsPlant
    from adaptive_ekf import AdaptiveEKF
    case = cases.realistic(0)
    gains = SlidingModeGains(np.array(LAMBDA, float), np.array(ETA, float), np.array(PHI, float),
                             float(UNCERTAINTY_BOUND))
    controller = SlidingModeController(basepath.NOMINAL, gains)
    plant = EffectsPlant(case.effects)
    est = AdaptiveEKF(replace(case.ekf, initial_state=tuple(plant.state)))
    inputs = []
    for k in range(STEPS):
        t, h = k * 0.01, 0.01
        pose, rate, acc = basepath.circle_reference(t + h, 6.0, 4.0, 100.0)
        forces, _ = controller.compute(est.state, pose, rate, acc)
        plant.step(forces, h)
        item = (forces.copy(), plant.measurement.copy(), dict(plant.counters), plant.dvl_velocity.copy(),
                plant.dvl_valid, h)
        est.step(*item)
        inputs.append(item)
    return inputs


def time_estimator(make, inputs) -> float:
    best = float("inf")
    for _ in range(3):
        est = make()
        start = time.perf_counter()
        for item in inputs:
            est.step(*item)
        best = min(best, (time.perf_counter() - start) / len(inputs))
    return best * 1e6


def main() -> int:
    import basepath
    import cases
    from adaptive_ekf import AdaptiveEKF
    from closed_loop import PaperEKF
    from fmus.common.compiled import describe
    from fmus.estimator.kalman import kalman_flow
    inputs = record_inputs()
    paper_inputs = [(f, m, c, d, v, h) for f, m, c, d, v, h in inputs]
    rows = {}
    rows["paper EKF (12 states), " + describe(kalman_flow)] = time_estimator(PaperEKF, paper_inputs)
    for label, config in [("adaptive, no DVL (13 states)", cases.NO_DVL),
                          ("adaptive, DVL (22 states)", cases.DVL),
                          ("adaptive, realistic filter (29 states)", cases.REALISTIC_FILTER)]:
        rows[label] = time_estimator(lambda c=config: AdaptiveEKF(c), inputs)
    if os.environ.get("SUBJUGATOR_KERNELS") != "python":
        env = dict(os.environ, SUBJUGATOR_KERNELS="python")
        out = subprocess.run([sys.executable, __file__, "--paper-only"], env=env, capture_output=True,
                             text=True, cwd=HERE, check=True)
        rows.update(json.loads(out.stdout.strip().splitlines()[-1]))
    report = {"step_us": rows, "steps": len(inputs), "python": sys.version.split()[0],
              "numpy": np.__version__, "machine": platform.processor() or platform.machine(),
              "cpus": os.cpu_count(), "load_average_1_5_15_min": os.getloadavg(),
              "note": "shared 2-core machine: other users' jobs inflate the times; compare ratios",
              "command": "/work/main/.venv/bin/python bench.py"}
    (HERE / "results" / "bench.json").write_text(json.dumps(report, indent=1))
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    if "--paper-only" in sys.argv:
        from closed_loop import PaperEKF
        from fmus.common.compiled import describe
        from fmus.estimator.kalman import kalman_flow
        inputs = record_inputs()
        print(json.dumps({"paper EKF (12 states), " + describe(kalman_flow): time_estimator(PaperEKF, inputs)}))
    else:
        sys.exit(main())

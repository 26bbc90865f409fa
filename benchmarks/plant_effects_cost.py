"""The plant's doStep cost with its effects off (the paper's plant) and on (the realistic levels, fmus/common/plant_effects.py REALISTIC).

    python -m benchmarks.plant_effects_cost [--steps 3000] [--repeats 7] [--json FILE]

The slave class is stepped in this interpreter (no FMI), with the compiled kernels
(SUBJUGATOR_KERNELS=pythran is set: a fallback to the Python source must not be timed).
The configurations alternate block by block, so that they see the same machine load;
the figure is the median over blocks of the mean microseconds per do_step.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from statistics import median

os.environ.setdefault("SUBJUGATOR_KERNELS", "pythran")

import numpy as np  # noqa: E402

from subjugator.fmus.common.plant_effects import REALISTIC  # noqa: E402
from subjugator.fmus.plant.plant_fmu import SubjugatorPlant  # noqa: E402
from subjugator.engine.inprocess import ModelUnit  # noqa: E402

H = 0.01
#: The configurations timed: name -> parameters.
CONFIGURATIONS = {
    "defaults (the paper's plant)": {},
    "sensors only (rates, dropouts, biases, DVL)": {k: v for k, (v, _) in REALISTIC.items()
                                                    if k.startswith(("period_", "dropout_", "gyro_", "compass_",
                                                                     "dvl"))},
    "every effect at the realistic levels": {**{k: v for k, (v, _) in REALISTIC.items()}, "current_north": 0.087,
                                         "current_east": 0.05},
}


def _plant(parameters: dict) -> SubjugatorPlant:
    unit = ModelUnit("plant", SubjugatorPlant)      # the in-process engine's own set-up path
    unit.instantiate()
    for name, value in parameters.items():
        unit.set_value(name, value)
    unit.initialize(0.0, None)
    return unit.slave


def _time_block(parameters: dict, forces: np.ndarray) -> float:
    slave = _plant(parameters)
    start = time.perf_counter()
    for k, f in enumerate(forces):
        slave.motor_input.set(f)
        if not slave.do_step(k * H, H):
            raise RuntimeError(slave.log_queue[-1].msg)
    return (time.perf_counter() - start) / len(forces) * 1e6


def forces(steps: int) -> np.ndarray:
    """Motor pairs pushing together (no net moment but the effects' own): surge, sway and heave
    back and forth, both signs, so that the dead zone and the reverse ratio act."""
    t = H * np.arange(steps)
    surge, sway, heave = 30.0 * np.sin(0.5 * t), 15.0 * np.sin(0.3 * t + 1.0), 20.0 * np.cos(0.4 * t)
    return np.column_stack([surge, surge, sway, sway, heave, heave])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)
    commands = forces(args.steps)
    times: dict[str, list[float]] = {name: [] for name in CONFIGURATIONS}
    for _ in range(args.repeats):
        for name, parameters in CONFIGURATIONS.items():
            times[name].append(_time_block(parameters, commands))
    result = {name: round(median(values), 2) for name, values in times.items()}
    result["load_average"] = os.getloadavg()[0]
    for name, value in result.items():
        print(f"{name}: {value}" + (" us/step" if name != "load_average" else ""))
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(result, handle, indent=2)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

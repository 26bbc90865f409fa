"""Proof: with default effects, EffectsPlant is the copied base plant, bit for bit, over 300 s.

The copied FMU class ``SubjugatorPlant`` (base/fmus/plant/plant.py, unchanged; needs
pythonfmu, so run with the project's venv) and :class:`plant_effects.EffectsPlant` are fed
the same motor forces: those the controller commanded in today's paper run
(reference/paper_inprocess.npz, the copied project's own in-process loop), plus a
random-force run.  Every true state and every measurement is compared with ``==`` at each
of the 30001 communication points, for hydro_scale 1 (seed 0), 4 (seed 3) with a 0.1 m/s
current, and 0.5 with random forces (seed 7).

    /work/main/.venv/bin/python verify_plant_bitexact.py
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

import basepath                                                  # noqa: F401  (base on sys.path)
from fmus.plant.plant import SubjugatorPlant                      # the copied base plant (FMI class)
from fmus.common.compiled import describe
from fmus.common.kinematics import rigid_body
from plant_effects import EffectsPlant, PlantEffects

HERE = Path(__file__).resolve().parent


def run_base(forces: np.ndarray, times: list[float], hydro_scale: float, seed: int, current) -> tuple:
    slave = SubjugatorPlant(instance_name="plant")
    slave.hydro_scale.set([hydro_scale])
    slave.current.set(current)
    slave.seed = seed
    slave.setup_experiment(times[0], times[-1], None)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    states, meas = [slave.state_output.get()], [slave.measurement_output.get()]
    for k in range(len(times) - 1):
        slave.motor_input.set(forces[k])
        assert slave.do_step(times[k], times[k + 1] - times[k]), [m.msg for m in slave.log_queue]
        states.append(slave.state_output.get())
        meas.append(slave.measurement_output.get())
    return np.array(states), np.array(meas)


def run_new(forces: np.ndarray, times: list[float], hydro_scale: float, seed: int, current) -> tuple:
    plant = EffectsPlant(PlantEffects(hydro_scale=hydro_scale, seed=seed, current_ned=tuple(current)))
    states, meas = [plant.state.copy()], [plant.measurement.copy()]
    for k in range(len(times) - 1):
        plant.step(forces[k], times[k + 1] - times[k])
        states.append(plant.state.copy())
        meas.append(plant.measurement.copy())
    return np.array(states), np.array(meas)


def main() -> int:
    ref = np.load(HERE / "reference" / "paper_inprocess.npz")
    columns = [str(c) for c in ref["columns"]]
    data = ref["data"]
    f_cols = [columns.index(f"controller.{m}") for m in basepath.vehicle.MOTOR_NAMES]
    paper_forces = data[1:, f_cols]            # the force applied over step k is recorded at row k+1
    steps = len(paper_forces)
    tick = round(0.01 * 1e9)
    times = [(k * tick) / 1e9 for k in range(steps + 1)]   # the master's nanosecond grid
    rng = np.random.default_rng(11)
    random_forces = np.clip(40.0 * rng.standard_normal((steps, 6)), -120, 120)
    cases = [("paper forces, hydro_scale 1, seed 0", paper_forces, 1.0, 0, [0.0, 0.0, 0.0]),
             ("paper forces, hydro_scale 4, seed 3, current (0.1, -0.05, 0)", paper_forces, 4.0, 3,
              [0.1, -0.05, 0.0]),
             ("random forces (some saturate), hydro_scale 0.5, seed 7", random_forces, 0.5, 7, [0.0, 0.0, 0.0])]
    report = {"kernel": describe(rigid_body), "steps": steps, "cases": []}
    ok = True
    for name, forces, scale, seed, current in cases:
        s0, m0 = run_base(forces, times, scale, seed, current)
        s1, m1 = run_new(forces, times, scale, seed, current)
        same_state = bool(np.array_equal(s0, s1)) and bool(np.array_equal(np.signbit(s0), np.signbit(s1)))
        same_meas = bool(np.array_equal(m0, m1)) and bool(np.array_equal(np.signbit(m0), np.signbit(m1)))
        if name.startswith("paper"):
            ref_states = data[:, [columns.index(f"plant.{n}") for n in basepath.STATE_NAMES]]
            if scale == 1.0:
                same_state = same_state and bool(np.array_equal(s1, ref_states))
        row = {"case": name, "state_bit_equal": same_state, "measurement_bit_equal": same_meas,
               "max_abs_state_difference": float(np.max(np.abs(s0 - s1))),
               "max_abs_measurement_difference": float(np.max(np.abs(m0 - m1))),
               "final_true_xy": s1[-1, 6:8].tolist()}
        ok = ok and same_state and same_meas
        report["cases"].append(row)
        print(json.dumps(row))
    report["verdict"] = "bit-identical" if ok else "DIFFERENT"
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "plant_bitexact.json").write_text(json.dumps(report, indent=2))
    print(report["verdict"], "kernel", report["kernel"])
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

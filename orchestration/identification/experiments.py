"""The identification experiments: excitation missions flown on the realistic system.

Each experiment is systems/realistic.ssd (every plant effect of plant_effects.REALISTIC,
the realistic sensors, the adaptive EKF) with the mission guidance flying an excitation
(fmus/guidance/excitation.py) from 8 m deep, recorded at every step.  ``make identify``
flies the fit runs and the held-out run, identifies from the fit runs alone, and scores
the result against the plant's known parameters (acceptance.py).
"""
from __future__ import annotations

import json
from pathlib import Path

from subjugator.fmus.common.plant_effects import REALISTIC

#: The depth the experiments fly at, m.
DEPTH = 8.0

#: Fit runs: every degree of freedom excited, each run two or three at once with signals
#: of their own (uncorrelated), the translational ones and yaw about a static offset.
FIT_MISSIONS: dict[str, dict] = {
    "surge_yaw_roll": {"duration": 120.0, "channels": [
        {"dof": "u", "signal": "prbs", "amplitude": 0.15, "offset": 0.2, "bit_time": 3.0, "seed": 5},
        {"dof": "r", "signal": "prbs", "amplitude": 8.0, "offset": 3.0, "bit_time": 2.0, "seed": 11},
        {"dof": "p", "signal": "chirp", "amplitude": 12.0, "f0": 0.1, "f1": 0.5}]},
    "sway_heave_pitch": {"duration": 120.0, "channels": [
        {"dof": "v", "signal": "prbs", "amplitude": 0.1, "offset": 0.12, "bit_time": 3.0, "seed": 7},
        {"dof": "w", "signal": "prbs", "amplitude": 0.08, "offset": 0.03, "bit_time": 2.5, "order": 5, "seed": 3},
        {"dof": "q", "signal": "chirp", "amplitude": 10.0, "f0": 0.1, "f1": 0.5}]},
    "zigzag_yaw_depth": {"duration": 120.0, "channels": [
        {"dof": "u", "signal": "chirp", "amplitude": 0.12, "offset": 0.25, "f0": 0.02, "f1": 0.2},
        {"dof": "r", "signal": "zigzag", "amplitude": 30.0, "switch_time": 6.0, "hold": 6.0},
        {"dof": "w", "signal": "zigzag", "amplitude": 1.0, "switch_time": 8.0, "hold": 6.0}]},
}
#: The held-out run: other signals and mixes, never fitted.
HELD_OUT_MISSIONS: dict[str, dict] = {
    "held_out": {"duration": 70.0, "channels": [
        {"dof": "u", "signal": "chirp", "amplitude": 0.12, "offset": 0.15, "f0": 0.03, "f1": 0.3},
        {"dof": "v", "signal": "prbs", "amplitude": 0.08, "offset": -0.05, "bit_time": 4.0, "seed": 19},
        {"dof": "r", "signal": "chirp", "amplitude": 10.0, "f0": 0.03, "f1": 0.3},
        {"dof": "w", "signal": "prbs", "amplitude": 0.06, "bit_time": 3.0, "order": 5, "seed": 23}]},
}


#: The plant without its unmodelled forces and without the current's drift (every other
#: effect and every sensor as realistic): where closed-loop output error is unbiased.
QUIET_PLANT = {**{f"plant.disturbance_std_{d}": 0.0 for d in ("u", "v", "w", "p", "q", "r")},
               "plant.current_gm_std": 0.0}


def mission_json(name: str, spec: dict) -> str:
    """The inline JSON of an excitation mission from 8 m deep."""
    return json.dumps({"type": "excitation", "name": name, "start": {"z": DEPTH}, **spec}, separators=(",", ":"))


def parameters(name: str, spec: dict, seed: int, extra: dict | None = None) -> dict[str, object]:
    """The run's --set values: the mission, the start depth, the seeds."""
    values: dict[str, object] = {"guidance.mission": mission_json(name, spec), "plant.initial_z": DEPTH,
                                 "estimator.initial_z": DEPTH, "plant.seed": seed}
    for sensor in ("gyro", "compass", "tilt", "depth", "dvl"):
        values[f"{sensor}.seed"] = seed
    values.update(extra or {})
    return values


def fly(name: str, spec: dict, out: Path, seed: int, extra: dict | None = None):
    """Fly one excitation on systems/realistic.ssd and write its run folder (every step)."""
    from subjugator import api
    run = api.simulate("realistic", parameters=parameters(name, spec, seed, extra), replace={"guidance": "mission"},
                       stop_time=spec["duration"])
    if not run.ok:
        raise RuntimeError(f"experiment {name}: {run.result.error}")
    run.save(out, output_interval=0.0)
    return run


def truth() -> dict[str, float]:
    """The realistic plant's true values of the identified parameters (plant_effects.REALISTIC
    on vehicle.NOMINAL)."""
    from subjugator.fmus.common.vehicle import DOF, NOMINAL
    from subjugator.systems.definitions import REALISTIC_PLANT
    values = {}
    for i, d in enumerate(DOF):
        values[f"added_mass_{d}"] = NOMINAL.added_mass[i] * REALISTIC_PLANT[f"added_mass_scale_{d}"]
        values[f"drag_{d}"] = NOMINAL.drag[i] * REALISTIC_PLANT[f"drag_scale_{d}"]
        values[f"linear_damping_{d}"] = REALISTIC_PLANT[f"linear_damping_{d}"]
    for name in ("buoyancy_ratio", "cg_x", "cg_z", "thruster_time_constant", "reverse_thrust_ratio"):
        values[name] = REALISTIC_PLANT[name]
    values["cg_y"] = REALISTIC_PLANT.get("cg_y", 0.0)
    for axis, value in zip("xyz", NOMINAL.inertia):
        values[f"inertia_{axis}"] = value
    values["thruster_deadband"] = REALISTIC["thruster_deadband"][0]
    return values

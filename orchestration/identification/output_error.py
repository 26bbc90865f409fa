"""Output-error refinement: the parameters that make the simulated sensors match the logged ones.

The model (model.Simulator: the plant's full model, fixed-step RK4) is run from the
measured state at the start of each window of ``window`` seconds under the logged motor
commands, and the residuals are the sensors minus the simulated states (plus the sensor
biases), each divided by its channel's scale.  Windows (multiple shooting; Bock and
Plitt 1984) keep the integrated states (yaw, depth) from drifting far on a long run.
scipy.optimize.least_squares (trust-region reflective, bounds keep the parameters
physical) minimises their sum of squares; the parameters' covariance is then
sigma^2 (J'J)^-1 at the solution, sigma^2 the residual variance (Ljung 1999 eq 9.18,
the Gauss-Newton approximation; it assumes white residuals, so it is a lower bound when
the disturbance colours them).  The channel scales start at the sensor noise levels and
are re-estimated once from the residuals (iteratively reweighted: each channel weighted
by the inverse of its own residual RMS).

Each run has nuisances of its own, fitted with the vehicle: the sensor biases (gyro,
compass) and the water current, one constant current a block of ``block`` seconds (the
current drifts over minutes; the DVL measures over ground, the drag acts on the velocity
through the water, eq 7).  The Jacobian's sparsity (a block's current acts only on its
windows) lets the finite differences perturb many nuisances at once.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import lil_matrix


from . import model
from .records import MEASURED, Record

#: Starting residual scale of each sensor (its unit): DVL 0.01 m/s, gyro 0.005 rad/s, tilt
#: and compass 0.01 and 0.02 rad, depth 0.02 m (the noise of measurement.py and the sensor FMUs).
START_SCALE = {"u": 0.01, "v": 0.01, "w": 0.01, "p": 0.005, "q": 0.005, "r": 0.005, "z": 0.02,
               "roll": 0.01, "pitch": 0.01, "yaw": 0.02}
#: Window of the multiple shooting, s, and the block of one constant current, s.
DEFAULT_WINDOW_S = 4.0
DEFAULT_BLOCK_S = 30.0
#: Relative finite-difference step of the Jacobian (in units of each parameter's scale).
DIFF_STEP = 1e-4
#: Lower and upper bound of each parameter, in its unit.
BOUNDS = {"thruster_time_constant": (0.0, 1.0), "reverse_thrust_ratio": (0.3, 1.0),
          "buoyancy_ratio": (0.9, 1.1), "cg_x": (-0.2, 0.2), "cg_y": (-0.2, 0.2), "cg_z": (-0.2, 0.2),
          "current_north": (-1.0, 1.0), "current_east": (-1.0, 1.0), "gyro_bias_p": (-0.05, 0.05),
          "gyro_bias_q": (-0.05, 0.05), "gyro_bias_r": (-0.05, 0.05), "compass_bias": (-0.3, 0.3)}


@dataclass
class Nuisances:
    """One run's nuisances: its sensor biases and one current per block of windows."""

    biases: np.ndarray                   # model.RUN_NUISANCES order
    currents: np.ndarray                 # blocks x 2 (north, east), m/s
    block_of: list[int]                  # the block of each window


@dataclass
class Fit:
    """The result: estimate, 1-sigma, correlation of the free vehicle parameters, the
    nuisances, and the fit's residuals."""

    theta: np.ndarray
    sigma: np.ndarray
    correlation: np.ndarray
    free: list[int]
    nuisances: list[Nuisances]
    scale: dict[str, float]
    residual_rms: dict[str, float]
    evaluations: int
    history: list[str] = field(default_factory=list)


def initial_state(record: Record, row: int, biases: np.ndarray) -> np.ndarray:
    """The twelve states at ``row`` from the sensors (their biases removed); north and east 0."""
    offsets = model.measured_offsets(biases)
    state = np.zeros(12)
    for quantity, index in model.STATE_INDEX.items():
        state[index] = record.values[quantity][row] - offsets.get(quantity, 0.0)
    return state


def windows(record: Record, length: float) -> list[tuple[int, int]]:
    """Row ranges [start, end] of consecutive windows of at least ``length`` s, each starting
    at a fresh DVL ping (so that the initial velocity is measured, not held) once every
    sensor has sampled, and each ending where the next starts (the thrusters' lag state
    carries over)."""
    rows = max(2, int(round(length / record.step)))
    first = max(int(record.samples[q][0]) if len(record.samples[q]) else len(record.time) for q in MEASURED)
    pings = record.samples["u"]
    pings = pings[pings >= first]
    starts = []
    for ping in pings:
        if not starts or ping - starts[-1] >= rows:
            starts.append(int(ping))
    return list(zip(starts[:-1], starts[1:]))


def window_errors(simulator: model.Simulator, record: Record, start: int, end: int, biases: np.ndarray,
                  thrust: np.ndarray | None = None) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Sensor minus simulated (biases added) of one window, per measured quantity, at its
    fresh samples; and the thrusters' state at its end."""
    offsets = model.measured_offsets(biases)
    states, thrust = simulator.run(initial_state(record, start, biases), record.commands[start:end + 1], thrust)
    errors = {}
    for quantity in MEASURED:
        rows = record.samples[quantity]
        rows = rows[(rows > start) & (rows <= end)]
        error = record.values[quantity][rows] - states[rows - start, model.STATE_INDEX[quantity]] \
            - offsets.get(quantity, 0.0)
        if quantity in ("roll", "yaw"):
            error = (error + np.pi) % (2.0 * np.pi) - np.pi          # wrapped to [-pi, pi)
        errors[quantity] = error
    return errors, thrust


def run_errors(theta: np.ndarray, record: Record, spans: list[tuple[int, int]], nuisance: Nuisances,
               deadband: float) -> list[dict[str, np.ndarray]]:
    """window_errors of every window of a run, the thrusters' state carried from one to the next."""
    simulators: dict[int, model.Simulator] = {}
    out = []
    thrust = None
    for (start, end), block in zip(spans, nuisance.block_of):
        if block not in simulators:
            simulators[block] = model.Simulator(theta, record.step, deadband, tuple(nuisance.currents[block]))
        errors, thrust = window_errors(simulators[block], record, start, end, nuisance.biases, thrust)
        out.append(errors)
    return out


class Layout:
    """Where each unknown sits in the fit's scaled vector z: the free vehicle parameters, then
    per run its biases and its blocks' currents."""

    def __init__(self, free: list[int], spans: list[list[tuple[int, int]]], records: list[Record], block: float):
        self.free = free
        self.block_of = [[int((r.time[s] - r.time[spans_r[0][0]]) // block) for s, _ in spans_r] if spans_r else []
                         for r, spans_r in zip(records, spans)]
        self.blocks = [max(b) + 1 if b else 0 for b in self.block_of]
        self.offsets = []
        at = len(free)
        for blocks in self.blocks:
            self.offsets.append(at)
            at += len(model.RUN_NUISANCES) + len(model.BLOCK_NUISANCES) * blocks
        self.size = at
        vehicle_scale = model.scales()[free]
        run_scale = [p.scale for p in model.RUN_NUISANCES]
        block_scale = [p.scale for p in model.BLOCK_NUISANCES]
        self.scale = np.concatenate([vehicle_scale] + [np.array(run_scale + block_scale * b) for b in self.blocks])

    def unpack(self, z: np.ndarray, theta0: np.ndarray) -> tuple[np.ndarray, list[Nuisances]]:
        values = z * self.scale
        theta = theta0.copy()
        theta[self.free] = values[:len(self.free)]
        nuisances = []
        for at, blocks, block_of in zip(self.offsets, self.blocks, self.block_of):
            k = len(model.RUN_NUISANCES)
            nuisances.append(Nuisances(values[at:at + k].copy(), values[at + k:at + k + 2 * blocks].reshape(blocks, 2),
                                       block_of))
        return theta, nuisances

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        lower, upper = [], []
        rows = [model.PARAMETERS[i] for i in self.free]
        for blocks in self.blocks:
            rows += list(model.RUN_NUISANCES) + list(model.BLOCK_NUISANCES) * blocks
        for parameter in rows:
            default = (-np.inf if parameter.name.startswith("cg_") or not parameter.physical else 0.0, np.inf)
            low, high = BOUNDS.get(parameter.name, default)
            lower.append(low / parameter.scale)
            upper.append(high / parameter.scale)
        return np.array(lower), np.array(upper)


def fit(records: list[Record], theta0: np.ndarray, free: list[int], window: float = DEFAULT_WINDOW_S,
        block: float = DEFAULT_BLOCK_S, deadband: float = 0.0, max_nfev: int = 40) -> Fit:
    """Refine ``theta0`` in the vehicle parameters ``free`` (indices of model.PARAMETERS), with
    every run's nuisances."""
    spans = [windows(r, window) for r in records]
    layout = Layout(free, spans, records, block)
    scale = dict(START_SCALE)

    def errors(z: np.ndarray) -> list[list[dict[str, np.ndarray]]]:
        theta, nuisances = layout.unpack(z, theta0)
        return [run_errors(theta, r, s, n, deadband) for r, s, n in zip(records, spans, nuisances)]

    def residuals(z: np.ndarray) -> np.ndarray:
        parts = [e / scale[q] for run in errors(z) for w in run for q, e in w.items()]
        value = np.concatenate(parts)
        return np.where(np.isfinite(value), value, 1e6)

    z0 = np.zeros(layout.size)
    z0[:len(free)] = theta0[free] / layout.scale[:len(free)]
    lower, upper = layout.bounds()
    z = np.clip(z0, lower, upper)
    sparsity = _sparsity(errors(z), layout)
    history = []
    result = None
    for _ in range(2):                 # fit, re-weight each channel by its residual RMS, fit again
        result = least_squares(residuals, z, bounds=(lower, upper), method="trf", diff_step=DIFF_STEP,
                               x_scale="jac", max_nfev=max_nfev, jac_sparsity=sparsity)
        z = result.x
        history.append(f"cost {result.cost:.4g} after {result.nfev} evaluations: {result.message}")
        scale = {q: max(v, 1e-9) for q, v in _rms(errors(z)).items()}
    jac = result.jac.toarray() if hasattr(result.jac, "toarray") else result.jac
    dof = max(len(result.fun) - len(z), 1)
    covariance = (2.0 * result.cost / dof) * np.linalg.pinv(jac.T @ jac)
    sigma_z = np.sqrt(np.maximum(np.diag(covariance), 0.0))
    n = len(free)
    safe = np.maximum(sigma_z[:n], 1e-300)
    correlation = covariance[:n, :n] / np.outer(safe, safe)
    theta, nuisances = layout.unpack(z, theta0)
    sigma = np.zeros(len(theta))
    sigma[free] = sigma_z[:n] * layout.scale[:n]
    return Fit(theta, sigma, correlation, free, nuisances, scale, _rms(errors(z)), result.nfev, history)


def _sparsity(errors: list[list[dict[str, np.ndarray]]], layout: Layout) -> lil_matrix:
    """Which unknowns each residual depends on: every vehicle parameter, its run's biases,
    and its block's current."""
    rows = sum(len(e) for run in errors for w in run for e in w.values())
    pattern = lil_matrix((rows, layout.size), dtype=int)
    row = 0
    n, k = len(layout.free), len(model.RUN_NUISANCES)
    for run, at, block_of in zip(errors, layout.offsets, layout.block_of):
        for w, block in zip(run, block_of):
            count = sum(len(e) for e in w.values())
            pattern[row:row + count, :n] = 1
            pattern[row:row + count, at:at + k] = 1
            pattern[row:row + count, at + k + 2 * block:at + k + 2 * block + 2] = 1
            row += count
    return pattern


def _rms(errors: list[list[dict[str, np.ndarray]]]) -> dict[str, float]:
    pooled: dict[str, list[np.ndarray]] = {q: [] for q in MEASURED}
    for run in errors:
        for w in run:
            for q, e in w.items():
                pooled[q].append(e)
    return {q: float(np.sqrt(np.mean(np.concatenate(v) ** 2))) if v and sum(map(len, v)) else 0.0
            for q, v in pooled.items()}

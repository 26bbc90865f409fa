"""The fit's starting point: per-DOF equation-error least squares on the measured motion.

Each degree of freedom i of eq 9, with the linear damping and the restoring forces of the
full model (plant_effects_kernel.py), is linear in its parameters once the acceleration
is known:

    M_ii nu_dot_i + D_L,i nu_i + d_i |nu_i| nu_i + g_i(eta) = tau_i,    tau = B f

(Smallwood and Whitcomb, IEEE J. Oceanic Eng. 28(2), 2003, identify each degree of
freedom so).  nu_dot comes from a Savitzky-Golay derivative of the measured velocity
(DVL) and rates (gyro) on a uniform grid; g(eta) of Fossen 2011 eq 4.6 is linear in
W - B and W r_g, so the six equations are stacked and solved together for the 18
hydrodynamic coefficients and the four restoring ones.  The Coriolis terms, the current
and the thruster lag are left out: this is only where the output-error fit starts.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import savgol_filter

from subjugator.fmus.common.plant_effects import GRAVITY
from subjugator.fmus.common.vehicle import DOF, NOMINAL, allocation_matrix, mass_matrix_diagonal

from . import model
from .records import Record

#: The grid of the equation error (s) and the Savitzky-Golay window (s) that smooths the
#: 5 Hz DVL enough to differentiate it.
GRID_STEP = 0.1
WINDOW_S = 1.5


def _on_grid(record: Record, quantity: str, grid: np.ndarray) -> np.ndarray:
    rows = record.samples[quantity]
    return np.interp(grid, record.time[rows], record.values[quantity][rows])


def regressors(record: Record) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, b, dof) of the stacked equations, dof the DOF of each row: the unknowns are
    M_ii (6), D_L,i (6), d_i (6), then W - B, W x_g, W y_g, W z_g."""
    grid = np.arange(record.time[0] + WINDOW_S, record.time[-1] - WINDOW_S, GRID_STEP)
    window = int(round(WINDOW_S / GRID_STEP)) | 1
    nu = np.array([_on_grid(record, q, grid) for q in DOF])
    smooth = savgol_filter(nu, window, 2, axis=1)
    rate = savgol_filter(nu, window, 2, deriv=1, delta=GRID_STEP, axis=1)
    phi, theta = (savgol_filter(_on_grid(record, q, grid), window, 2) for q in ("roll", "pitch"))
    forces = np.array([np.interp(grid, record.time, np.clip(record.commands[:, j], -NOMINAL.thrust_max,
                                                            NOMINAL.thrust_max)) for j in range(6)])
    tau = savgol_filter(allocation_matrix(NOMINAL) @ forces, window, 2, axis=1)
    sth, cth, sph, cph = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    restoring = np.array([[sth, 0 * sth, 0 * sth, 0 * sth], [-cth * sph, 0 * sth, 0 * sth, 0 * sth],
                          [-cth * cph, 0 * sth, 0 * sth, 0 * sth], [0 * sth, 0 * sth, -cth * cph, cth * sph],
                          [0 * sth, cth * cph, 0 * sth, sth], [0 * sth, -cth * sph, -sth, 0 * sth]])
    rows_a, rows_b = [], []
    n = len(grid)
    for i in range(6):
        block = np.zeros((n, 22))
        block[:, i] = rate[i]
        block[:, 6 + i] = smooth[i]
        block[:, 12 + i] = np.abs(smooth[i]) * smooth[i]
        block[:, 18:] = restoring[i].T
        rows_a.append(block)
        rows_b.append(tau[i])
    return np.vstack(rows_a), np.concatenate(rows_b), np.repeat(np.arange(6), n)


def start(records: list[Record]) -> np.ndarray:
    """The parameter vector the output-error fit starts from (model.PARAMETERS order):
    the equation-error solution, each equation weighted by its DOF's force scale, held
    physical (M_ii at least the rigid part, damping and drag not negative)."""
    parts = [regressors(r) for r in records]
    a, b = np.vstack([p[0] for p in parts]), np.concatenate([p[1] for p in parts])
    dof = np.concatenate([p[2] for p in parts])
    spread = np.array([max(float(np.std(b[dof == i])), 1e-9) for i in range(6)])
    weights = 1.0 / spread[dof]
    solution, *_ = np.linalg.lstsq(a * weights[:, None], b * weights, rcond=None)
    theta = model.start_vector()
    rigid = mass_matrix_diagonal(NOMINAL) - np.asarray(NOMINAL.added_mass)
    weight = NOMINAL.mass * GRAVITY
    for i, d in enumerate(DOF):
        theta[model.INDEX[f"added_mass_{d}"]] = max(solution[i] - rigid[i], 0.0)
        theta[model.INDEX[f"linear_damping_{d}"]] = max(solution[6 + i], 0.0)
        theta[model.INDEX[f"drag_{d}"]] = max(solution[12 + i], 0.0)
    theta[model.INDEX["buoyancy_ratio"]] = 1.0 - solution[18] / weight
    for k, axis in enumerate("xyz"):
        theta[model.INDEX[f"cg_{axis}"]] = solution[19 + k] / weight
    return theta

"""The initial estimation error of a Monte Carlo run, drawn from the estimator's own P0.

A consistency test (NEES against its chi-square band) holds only if the initial error is
a draw from the initial covariance the filter states (Bar-Shalom, Li and Kirubarajan,
Estimation with Applications to Tracking and Navigation, 2001, section 5.4.2: x(0) -
x^(0|0) ~ N(0, P(0|0))).  A fixed offset, the same in every run, is a bias the ensemble
cannot average, and where a state is unobservable (north and east without absolute
aiding) it stays for the whole run.  So each seed draws e0 ~ N(0, diag(initial_std^2))
from its own stream, and every candidate of a seed gets the same e0 (paired):

* the adaptive EKF as its ``initial_offset_<state>`` (its estimate starts at the
  plant's initial state plus the offset);
* the paper's EKF, which has no offset, as ``initial_<state>`` = the plant's initial
  state + e0.
"""
from __future__ import annotations

import functools
from pathlib import Path
from typing import Mapping

import numpy as np
from fmpy import read_model_description

from subjugator.fmus.common.vehicle import STATE_NAMES
from subjugator.ssp import read_ssd

#: The seed offset of the initial-error stream PCG64(SeedSequence([seed, k])), apart from
#: the plant's (1-7, plant_effects.STREAMS) and the sensors' (11-18).
INITIAL_ERROR_STREAM = 21


@functools.lru_cache(maxsize=64)
def estimator_initial(system: Path) -> tuple[np.ndarray, bool]:
    """The estimator's initial_std_<state> in ``system`` (its binding, else the FMU's start),
    and whether it has initial offsets (the adaptive EKF) or not (the paper's EKF)."""
    structure = read_ssd(system)
    estimator = structure.component("estimator")
    variables = read_model_description(str(structure.source_path(estimator)), validate=False).modelVariables
    starts = {v.name: v.start for v in variables}
    std = np.array([float(estimator.parameters.get(f"initial_std_{n}", (None, starts[f"initial_std_{n}"]))[1])
                    for n in STATE_NAMES])
    return std, "initial_offset_x" in starts


def initial_error(seed: int, std: np.ndarray) -> np.ndarray:
    """e0 ~ N(0, diag(std^2)) of ``seed``, SI (the twelve states of eq 2)."""
    stream = np.random.Generator(np.random.PCG64(np.random.SeedSequence([seed, INITIAL_ERROR_STREAM])))
    return stream.standard_normal(len(STATE_NAMES)) * np.asarray(std, float)


def initial_error_parameters(system: Path, seed: int, plant_initial: Mapping[str, float]) -> dict[str, float]:
    """The estimator parameters that start ``system``'s estimate at the plant's initial state
    plus the seed's draw (``plant_initial``: the states the run sets, the others 0)."""
    std, has_offsets = estimator_initial(Path(system).resolve())
    error = initial_error(seed, std)
    if has_offsets:
        return {f"estimator.initial_offset_{n}": float(e) for n, e in zip(STATE_NAMES, error)}
    return {f"estimator.initial_{n}": float(plant_initial.get(n, 0.0) + e) for n, e in zip(STATE_NAMES, error)}

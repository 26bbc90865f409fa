"""Filter consistency over an ensemble of N runs, instant by instant (Bar-Shalom, Li and
Kirubarajan, Estimation with Applications to Tracking and Navigation, 2001, section
5.4.2): not the time average of the ensemble NEES, which hides the instants it leaves
the band, but the fraction of instants at which it is inside, with the instants above
(over-confident: the errors larger than P says) and below (under-confident: P larger
than the errors) counted apart.

* NEES: eps_bar(k) = 1/N sum_i eps_i(k) against chi2(N n) / N at each instant
  (eq 5.4.2-4 to -6), n = 12 vehicle states;
* NIS: the sum over runs of NIS_i(k) against chi2(sum_i m_i(k)), m_i(k) the number of
  measurements run i fused at instant k (runs may fuse different sensors at one instant:
  dropouts), instants where no run fused skipped;
* NIS per sensor: each step's fused sensor groups read from the plant's sample
  counters (a group is fused at the step its counter changes); the steps that fused one
  set of groups pool that set's NIS, against the band of their mean, chi2(M m) / M for
  M samples, and each sample against chi2(m).  A group fused at every step with the
  others (the gyro at the step) is alone on the steps the others skip; a group never
  alone is reported in the sets it is fused with.  Where the estimator gives each
  group's NIS itself (``estimator.nis_<group>``, ``estimator.nis_dim_<group>``) those
  are used instead;
* NIS whiteness: the normalised autocorrelation test (.inference.whiteness) on each
  set's standardised NIS sequence (NIS - m) / sqrt(2 m), zero-mean and white when the
  filter is consistent.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from subjugator.fmus.common.measurement import GROUP_NAMES, SENSOR_GROUPS

from .inference import chi2_band, chi2_quantile, whiteness

#: The confidence of every band here.
CONFIDENCE = 0.95
#: Lags of the whiteness test.
WHITENESS_LAGS = 10
#: A set of sensor groups is reported on its own when it is at least this share of the
#: fused steps (and MIN_SET_SAMPLES of them); rarer sets (a dropout's combinations) are
#: pooled as "other".
MIN_SET_SHARE = 0.01
MIN_SET_SAMPLES = 50
#: Measurements per group (the DVL: three body velocities).
GROUP_DIMENSION = {**{g: len(i) for g, i in SENSOR_GROUPS.items()}, "dvl": 3}


@dataclass(frozen=True)
class BandFractions:
    """How much of the time a statistic is inside its per-instant band, and on which side it leaves."""

    inside: float
    above: float          # over-confident
    below: float          # under-confident
    instants: int

    def as_dict(self) -> dict:
        return asdict(self)


def _fractions(values: np.ndarray, low: np.ndarray, high: np.ndarray) -> BandFractions:
    count = len(values)
    if count == 0:
        return BandFractions(float("nan"), float("nan"), float("nan"), 0)
    above, below = values > high, values < low
    return BandFractions(float(np.mean(~above & ~below)), float(np.mean(above)), float(np.mean(below)), count)


def nees_fractions(nees_runs: list[np.ndarray], dim: int, skip: int = 1) -> BandFractions:
    """The ensemble NEES against its per-instant band; ``skip``: the first rows (the
    initial row is the prior, not an estimate)."""
    stacked = np.vstack([np.asarray(r, float)[skip:] for r in nees_runs])
    low, high = chi2_band(dim, stacked.shape[0], CONFIDENCE)
    mean = stacked.mean(axis=0)
    return _fractions(mean, np.full_like(mean, low), np.full_like(mean, high))


def nees_run_fractions(nees: np.ndarray, dim: int, skip: int = 1) -> BandFractions:
    """One run's NEES against the single-run band chi2(n): the run's own share."""
    values = np.asarray(nees, float)[skip:]
    low, high = chi2_band(dim, 1, CONFIDENCE)
    return _fractions(values, np.full_like(values, low), np.full_like(values, high))


def _sum_band(dof: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    tail = 0.5 * (1.0 - CONFIDENCE)
    return (np.array([chi2_quantile(tail, d) for d in dof]), np.array([chi2_quantile(1.0 - tail, d) for d in dof]))


def nis_fractions(nis_runs: list[np.ndarray], dim_runs: list[np.ndarray], skip: int = 1) -> BandFractions:
    """The ensemble NIS against the per-instant band of its sum (instants where some run fused)."""
    nis = np.vstack([np.asarray(r, float)[skip:] for r in nis_runs]).sum(axis=0)
    dof = np.vstack([np.asarray(r, float)[skip:] for r in dim_runs]).sum(axis=0)
    fused = dof > 0
    low, high = _sum_band(dof[fused])
    return _fractions(nis[fused], low, high)


def fused_labels(counts: dict[str, np.ndarray], nis_dim: np.ndarray) -> np.ndarray:
    """Each step's fused groups as a label ("gyro+tilt"), "" where none; a step whose
    counters do not add up to ``nis_dim`` is labelled "?" (and left out of the sets)."""
    groups = [g for g in GROUP_NAMES if g in counts]
    steps = len(nis_dim)
    changed = {g: np.concatenate(([False], np.diff(np.asarray(counts[g], float)) != 0.0)) for g in groups}
    labels = np.empty(steps, dtype=object)
    for k in range(steps):
        fused = [g for g in groups if changed[g][k]]
        total = sum(GROUP_DIMENSION[g] for g in fused)
        labels[k] = "+".join(fused) if total == int(nis_dim[k]) else "?"
        if int(nis_dim[k]) == 0 and not fused:
            labels[k] = ""
    return labels


def per_set_nis(runs: list[dict]) -> dict[str, dict]:
    """Per sensor (or set of groups fused together): pooled NIS, its bands, whiteness.
    ``runs``: per run {"labels": array of labels, "nis": array, "nis_dim": array} or,
    from an estimator that gives them, {"groups": {group: (nis, dim)}}."""
    pooled: dict[str, list[tuple[np.ndarray, int]]] = {}
    for run in runs:
        if "groups" in run:
            for group, (nis, dim) in run["groups"].items():
                dim = np.asarray(dim)
                keep = dim > 0
                if keep.any():
                    pooled.setdefault(group, []).append((np.asarray(nis, float)[keep], int(np.max(dim[keep]))))
            continue
        labels, nis, dims = run["labels"], np.asarray(run["nis"], float), np.asarray(run["nis_dim"])
        for label in sorted({str(a) for a in labels} - {"", "?"}):
            keep = labels == label
            pooled.setdefault(label, []).append((nis[keep], int(dims[keep][0])))
    total = sum(len(p[0]) for parts in pooled.values() for p in parts)
    rare = [label for label, parts in pooled.items()
            if sum(len(p[0]) for p in parts) < max(MIN_SET_SAMPLES, MIN_SET_SHARE * total)]
    out: dict[str, dict] = {}
    if rare:
        out["other"] = {"sets": sorted(rare), "samples": int(sum(len(p[0]) for r in rare for p in pooled.pop(r)))}
    for label, parts in pooled.items():
        m = parts[0][1]
        values = np.concatenate([p[0] for p in parts])
        low, high = chi2_band(m, len(values), CONFIDENCE)
        single_low, single_high = chi2_band(m, 1, CONFIDENCE)
        standardised = [(p[0] - m) / np.sqrt(2.0 * m) for p in parts if len(p[0]) > WHITENESS_LAGS + 1]
        white = whiteness(standardised, WHITENESS_LAGS, CONFIDENCE) if standardised else None
        out[label] = {"dimension": m, "samples": int(len(values)), "runs": len(parts),
                      "mean": float(np.mean(values)), "band_of_mean_95": [low, high],
                      "mean_in_band": bool(low <= np.mean(values) <= high),
                      "fraction_in_single_band_95": float(np.mean((values >= single_low) & (values <= single_high))),
                      "whiteness": None if white is None else
                      {"rho": list(white.rho), "band": white.band, "white": white.white}}
    return out


def consistency_arrays(result) -> dict[str, np.ndarray]:
    """What a run keeps for the ensemble tests (its analysis, in the run's process): NIS,
    its dimension, the plant's sample counters and any per-group NIS of the estimator."""
    kept = {}
    columns = set(result.columns)
    for name in ("estimator.nis", "estimator.nis_dim"):
        if name in columns:
            kept[name.split(".")[1]] = result.column(name)
    # The sample counters the estimator reads: those of the sensor FMUs where the system has
    # them (the plant's own counters are then left unconnected), else the plant's.
    sensor_counters = {c.rsplit(".count_", 1)[1]: c for c in columns if ".count_" in c
                       and not c.startswith(("plant.", "estimator."))}
    for group in GROUP_NAMES:
        for name in (f"estimator.nis_{group}", f"estimator.nis_dim_{group}"):
            if name in columns:
                kept[name.replace(".", "__")] = result.column(name)
        counter = sensor_counters.get(group) if sensor_counters else f"plant.count_{group}"
        if counter in columns:
            kept[f"plant__count_{group}"] = result.column(counter)
    return kept


def nis_run(arrays: dict[str, np.ndarray]) -> dict | None:
    """One run's entry for per_set_nis from its kept arrays (None: the estimator gives no NIS)."""
    groups = {g: (arrays[f"estimator__nis_{g}"], arrays[f"estimator__nis_dim_{g}"]) for g in GROUP_NAMES
              if f"estimator__nis_{g}" in arrays and f"estimator__nis_dim_{g}" in arrays}
    if groups:
        return {"groups": groups}
    if "nis" not in arrays or "nis_dim" not in arrays:
        return None
    counts = {g: arrays[f"plant__count_{g}"] for g in GROUP_NAMES if f"plant__count_{g}" in arrays}
    return {"labels": fused_labels(counts, arrays["nis_dim"]), "nis": arrays["nis"], "nis_dim": arrays["nis_dim"]}


def ensemble_report(nees_runs: list[np.ndarray], nees_dim: int, nis_runs: list[dict | None]) -> dict:
    """Every ensemble figure of a set of runs of one case, as JSON-ready data."""
    report: dict = {"runs": len(nees_runs), "nees_dim": nees_dim,
                    "nees_band_95": list(chi2_band(nees_dim, len(nees_runs), CONFIDENCE)),
                    "nees": nees_fractions(nees_runs, nees_dim).as_dict()}
    usable = [r for r in nis_runs if r is not None]
    if usable and len(usable) == len(nis_runs) and all("nis" in r for r in usable):
        report["nis"] = nis_fractions([r["nis"] for r in usable], [r["nis_dim"] for r in usable]).as_dict()
    if usable:
        report["nis_per_sensor"] = per_set_nis(usable)
    return report

"""The evaluation's report: report.md (Markdown, figures beside it) and summary.json, from
every run's metrics and kept arrays (orchestration/studies/evaluation.py says what is
measured, orchestration/studies/ensemble_consistency.py how consistency is judged)."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from subjugator.reports.consistency import NEES_DIM

from . import evaluation
from .ensemble_consistency import ensemble_report, nis_run
from .inference import ALPHA

METRIC = {m.key: m for m in evaluation.METRICS}


def _g(value, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not np.isfinite(value)):
        return "-"
    return f"{value:.{digits}g}"


def consistency(arrays: dict[tuple[str, str], list[dict]]) -> dict[str, dict[str, dict]]:
    """scenario -> candidate -> the ensemble figures of its runs (those that kept a NEES)."""
    out: dict[str, dict[str, dict]] = {}
    for (scenario, candidate), runs in arrays.items():
        kept = [r for r in runs if "nees" in r]
        if len(kept) >= 2:
            out.setdefault(scenario, {})[candidate] = ensemble_report(
                [r["nees"] for r in kept], NEES_DIM, [nis_run(r) for r in kept])
    return out


def _metric_table(rows: list[dict]) -> list[str]:
    lines = ["| metric | candidate | runs | mean | 95 % CI (bootstrap) | worst | worst scenario (seed) |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        m = METRIC[r["metric"]]
        extra = ""
        if r.get("failed"):
            extra += f", {r['failed']} failed"
        if r.get("not_settled"):
            extra += f", {r['not_settled']} never settled (counted as their duration)"
        if "mean" not in r:
            lines.append(f"| {m.label} [{m.unit}] | {r['candidate']} | {r['runs']}{extra} | - | - | - | - |")
            continue
        lines.append(f"| {m.label} [{m.unit}] | {r['candidate']} | {r['runs']}{extra} | {_g(r['mean'], 4)} "
                     f"| [{_g(r['ci_low'], 4)}, {_g(r['ci_high'], 4)}] | {_g(r['worst'], 4)} "
                     f"| {r['worst_scenario']} ({r['worst_seed']}) |")
    return lines


def _comparison_table(rows: list[dict]) -> list[str]:
    lines = ["| metric | a | b | pairs | mean a - b [95 % CI] | Wilcoxon p | Holm p | paired t (p) | verdict |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        m = METRIC[r["metric"]]
        lines.append(f"| {m.label} [{m.unit}] | {r['a']} | {r['b']} | {r['pairs']} | {_g(r['mean_difference'], 3)} "
                     f"[{_g(r['ci_low'], 3)}, {_g(r['ci_high'], 3)}] | {r['wilcoxon_p']:.2g} | {r['holm_p']:.2g} "
                     f"| {r['t']:.2f} ({r['t_p']:.2g}) | {r['verdict']} |")
    return lines


def _share(f: dict) -> str:
    return f"{100 * f['inside']:.0f} / {100 * f['above']:.0f} / {100 * f['below']:.0f}"


def _consistency_tables(found: dict[str, dict[str, dict]]) -> list[str]:
    candidates = [c for c in evaluation.CANDIDATES if any(c in v for v in found.values())]
    lines = ["Ensemble NEES per instant, % of the time inside / above (over-confident) / below "
             "(under-confident) the 95 % band of the average of the runs (chi2(N n) / N, n = 12):", "",
             "| scenario | band | " + " | ".join(candidates) + " |", "|---|---|" + "---|" * len(candidates)]
    for scenario, per in found.items():
        band = next(iter(per.values()))["nees_band_95"]
        cells = [(_share(per[c]["nees"]) + (" (diag. P)" if c.endswith("+ekf") else "")) if c in per else "-"
                 for c in candidates]
        lines.append(f"| {scenario} | [{band[0]:.1f}, {band[1]:.1f}] | " + " | ".join(cells) + " |")
    lines += ["", "NIS of the adaptive EKF (the paper's EKF gives none): ensemble per instant, % inside / above / "
              "below the band of its sum; then per sensor (set of sensor groups fused at one step): pooled mean "
              "against the band of the mean, share of single samples in the chi2(m) 95 % band, whiteness "
              "(normalised autocorrelation, lags 1-10, largest |rho| against its Bonferroni band):", "",
              "| scenario | candidate | ensemble NIS | sensor set (m) | mean [band] | single in band | "
              "whiteness: max abs rho / band |", "|---|---|---|---|---|---|---|"]
    for scenario, per in found.items():
        for candidate, report in per.items():
            if "nis_per_sensor" not in report:
                continue
            ensemble = _share(report["nis"]) if "nis" in report else "-"
            for label, s in sorted(report["nis_per_sensor"].items()):
                if label == "other":
                    lines.append(f"| {scenario} | {candidate} | {ensemble} | {len(s['sets'])} rarer sets | "
                                 f"{s['samples']} samples, not tested | | |")
                    ensemble = ""
                    continue
                band = s["band_of_mean_95"]
                white = s["whiteness"]
                whiteness = "-" if white is None else (f"{max(abs(r) for r in white['rho']):.3f} / {white['band']:.3f} "
                                                       f"({'white' if white['white'] else 'NOT white'})")
                lines.append(f"| {scenario} | {candidate} | {ensemble} | {label} ({s['dimension']}) | "
                             f"{s['mean']:.2f} [{band[0]:.2f}, {band[1]:.2f}] | "
                             f"{100 * s['fraction_in_single_band_95']:.0f} % | {whiteness} |")
                ensemble = ""
    return lines


def write_report(out: Path, observed: dict, arrays: dict, meta: dict, plots: bool) -> dict:
    """report.md and the figures; the summary (summary.json's content) returned."""
    rows = evaluation.metric_rows(observed)
    tests = evaluation.comparisons(observed)
    found = consistency(arrays)
    figures = []
    if plots:
        from .evaluation_figures import write_figures
        figures = write_figures(out, rows, observed, arrays, found)
    durations = ", ".join(f"{k} {v:g} s" for k, v in meta["durations_s"].items())
    lines = ["# Evaluation", "",
             f"Scenario set **{meta['scenario_set']}** ({len(meta['scenarios'])} scenarios: {durations}), "
             f"**{meta['seeds']} seeds** each, every candidate on the same scenarios and seeds (paired).  "
             f"Made by `{meta['command'] or 'subjugator study evaluate'}`"
             + (f" in {meta['wall_time_s']:.0f} s on {meta['workers']} workers" if meta.get("wall_time_s") else "")
             + (f" ({meta['kept_from_before']} of its {meta['runs']} runs kept from an earlier invocation)."
                if meta.get("kept_from_before") else "."),
             "", "Candidates: controller + estimator (smc: the paper's sliding-mode controller; pd: eq 16's PD; "
             "flpd: the feedback-linearising cascaded PD, moments allocated first; ekf: the paper's EKF; adaptive: "
             "the adaptive EKF in the preset of the scenario's plant).  Metrics: orchestration/studies/evaluation.py.",
             "", "## Metrics", "", "Mean over every run of the set, 95 % percentile-bootstrap interval of the mean "
             "(4,000 resamples), the worst run and where it was.", "", *_metric_table(rows), "",
             "## Paired comparisons", "",
             f"Per (scenario, seed) differences a - b.  Decided by the two-sided Wilcoxon signed-rank test (normal "
             f"approximation), Holm-adjusted over the comparisons of each metric, at {ALPHA}; the paired t test is "
             "given beside it.  \"not significant\" where the adjusted p is not below it.", "",
             *_comparison_table(tests), "", "## Consistency", "", *_consistency_tables(found), ""]
    if figures:
        lines += ["## Figures", ""] + [f"![{name}]({name})" for name in figures] + [""]
    (out / "report.md").write_text("\n".join(lines), encoding="utf-8")
    return {"meta": meta, "metrics": rows, "comparisons": tests, "consistency": found}

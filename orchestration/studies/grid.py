"""The runs of a study: grid axes, as parsed from ``--grid`` options, and the plan of
one run per grid point and seed, in grid order (the first axis varies slowest,
seeds fastest).  A planned run is plain data (parameters, replacement FMUs, the
experiment), so that it can run in any process on any machine."""
from __future__ import annotations

import hashlib
import itertools
import json
import shlex
from dataclasses import dataclass
from pathlib import Path

from subjugator.catalog import resolve_fmu
from subjugator.errors import ConfigurationError

SEED_KEY = "*.seed"
#: The per-run analysis of a sweep (metrics.json, the table's metrics, path.csv), as
#: ``module:function`` (.runner.perform imports it in the run's process).
SWEEP_ANALYSIS = "subjugator.studies.runner:sweep_report"


@dataclass(frozen=True)
class GridAxis:
    """One ``--grid`` option: the names it sets and its values, in order."""

    key: str                 # as written, the table's column name
    names: tuple[str, ...]   # component.variable, or a component name (replacement)
    values: tuple[str, ...]


@dataclass(frozen=True)
class Experiment:
    """What a run simulates besides its parameters: the system file, the experiment, and
    what is measured of the result (``analysis``, a ``module:function`` taking the
    RunTask, the RunResult, the wall and the CPU time and returning a RunReport)."""

    system: str                             # the system file (.ssd or .ssp), as the client has it
    stop_time: float | None = None
    step: float | None = None
    algorithm: str | None = None
    tracking_bound: float | None = None     # m; None: subjugator run's default (TRACKING_BOUND_M)
    analysis: str = SWEEP_ANALYSIS


@dataclass(frozen=True)
class RunSpec:
    """One run: its place in the study and what it sets; picklable, no command line."""

    index: int
    run_id: str
    settings: tuple[tuple[str, str], ...]     # (grid key, value) for the table
    parameters: tuple[tuple[str, object], ...]   # (component.variable, value), later ones win
    replacements: tuple[tuple[str, str], ...]  # (component, FMU file)
    keep_timeseries: bool = False

    def fingerprint(self, experiment: Experiment, inputs: tuple[str, ...] = ()) -> str:
        """What makes a result this run's, for --resume: its settings, the experiment and
        ``inputs`` (the content keys of the system file and of the FMUs it loads); a run
        folder whose record holds another fingerprint is rerun.  The analysis counts when
        it is not the sweep's, so that a sweep's fingerprints stay those it always had."""
        measured = [experiment.analysis] if experiment.analysis != SWEEP_ANALYSIS else []
        text = json.dumps([self.settings, self.parameters, self.replacements,
                           [experiment.stop_time, experiment.step, experiment.algorithm,
                            experiment.tracking_bound, *measured], list(inputs)])
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    def command(self, experiment: Experiment, out: Path) -> str:
        """The ``subjugator run`` that does this run alone (for metrics.json and the user)."""
        words = ["subjugator", "run", "--system", experiment.system, "--no-plots", "--out", str(out)]
        for option, value in (("--stop-time", experiment.stop_time), ("--step", experiment.step),
                              ("--algorithm", experiment.algorithm),
                              ("--tracking-bound", experiment.tracking_bound)):
            if value is not None:
                words += [option, repr(value) if isinstance(value, float) else str(value)]
        words += [w for name, value in self.parameters for w in ("--set", f"{name}={value}")]
        words += [w for name, path in self.replacements for w in ("--replace", f"{name}={path}")]
        return " ".join(shlex.quote(w) for w in words)


def parse_grid(items: list[str]) -> list[GridAxis]:
    """``--grid`` options to axes; a clear error for anything malformed."""
    axes = []
    for item in items:
        key, sep, values = item.partition("=")
        key = key.strip()
        names = tuple(n.strip() for n in key.split("+"))
        listed = tuple(v.strip() for v in values.split(",") if v.strip())
        if not sep or not key or not all(names) or not listed:
            raise ConfigurationError(f"--grid {item!r}: expected NAME=V1,V2,... (NAME: component.variable, "
                                     "a+b for names that move together, or a component for its FMU)")
        if any("." not in n for n in names) and len(names) > 1:
            raise ConfigurationError(f"--grid {item!r}: a component's FMU cannot be linked with '+'")
        axes.append(GridAxis(key, names, listed))
    keys = [a.key for a in axes]
    if len(set(keys)) != len(keys):
        raise ConfigurationError(f"--grid: a key is given twice among {', '.join(keys)}")
    return axes


def plan(axes: list[GridAxis], seeds: int | None, *, fmu_dir: Path, fixed: list[tuple[str, str]],
         keep: list[dict[str, str]]) -> list[RunSpec]:
    """The runs of the grid, in grid order: ``fixed`` parameters first, then the axes',
    then the seed (a later value of the same name wins, as with repeated --set)."""
    if seeds is not None and any(SEED_KEY in a.names for a in axes):
        raise ConfigurationError(f"--seeds and --grid {SEED_KEY} both set the noise seed; use one")
    combos = list(itertools.product(*[a.values for a in axes]))
    seed_values = [str(s) for s in range(seeds)] if seeds is not None else [None]
    width = max(4, len(str(len(combos) * len(seed_values) - 1)))
    specs = []
    for combo in combos:
        for seed in seed_values:
            settings = [(a.key, v) for a, v in zip(axes, combo)]
            parameters = list(fixed)
            replacements = []
            for axis, value in zip(axes, combo):
                for name in axis.names:
                    if "." in name:
                        parameters.append((name, value))
                    else:
                        replacements.append((name, str(resolve_fmu(value, fmu_dir))))
            if seed is not None:
                settings.append((SEED_KEY, seed))
                parameters.append((SEED_KEY, seed))
            keep_series = any(all(dict(settings).get(k) == v for k, v in want.items()) for want in keep)
            index = len(specs)
            specs.append(RunSpec(index, f"r{index:0{width}d}", tuple(settings), tuple(parameters),
                                 tuple(replacements), keep_series))
    return specs

"""The runs of a sweep: grid axes, as parsed from ``--grid`` options, and the plan of
one command line per run, in grid order (the first axis varies slowest, seeds
fastest)."""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from pathlib import Path

from orchestration.catalog import resolve_fmu
from orchestration.errors import ConfigurationError
from orchestration.process import subjugator_command

SEED_KEY = "plant.seed"


@dataclass(frozen=True)
class GridAxis:
    """One ``--grid`` option: the names it sets and its values, in order."""

    key: str                 # as written, the table's column name
    names: tuple[str, ...]   # component.variable, or a component name (replacement)
    values: tuple[str, ...]


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs, picklable for Dask."""

    index: int
    run_id: str
    settings: tuple[tuple[str, str], ...]     # (grid key, value) for the table
    command: tuple[str, ...]
    run_dir: str
    keep_timeseries: bool = False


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


def plan(axes: list[GridAxis], seeds: int | None, *, system: Path, out: Path, fmu_dir: Path,
         stop_time: float | None, step: float | None, fixed: list[str],
         keep: list[dict[str, str]], algorithm: str | None = None) -> list[RunSpec]:
    """The runs of the grid, in grid order, each with its full command line."""
    if seeds is not None and any(SEED_KEY in a.names for a in axes):
        raise ConfigurationError(f"--seeds and --grid {SEED_KEY} both set the noise seed; use one")
    combos = list(itertools.product(*[a.values for a in axes]))
    seed_values = [str(s) for s in range(seeds)] if seeds is not None else [None]
    specs = []
    width = max(4, len(str(len(combos) * len(seed_values) - 1)))
    for combo in combos:
        for seed in seed_values:
            index = len(specs)
            run_id = f"r{index:0{width}d}"
            run_dir = out / "runs" / run_id
            settings = [(a.key, v) for a, v in zip(axes, combo)]
            command = subjugator_command("run", "--system", str(system), "--no-plots", "--out", str(run_dir))
            if stop_time is not None:
                command += ["--stop-time", repr(stop_time)]
            if step is not None:
                command += ["--step", repr(step)]
            if algorithm is not None:
                command += ["--algorithm", algorithm]
            for item in fixed:
                command += ["--set", item]
            for axis, value in zip(axes, combo):
                for name in axis.names:
                    if "." in name:
                        command += ["--set", f"{name}={value}"]
                    else:
                        command += ["--replace", f"{name}={resolve_fmu(value, fmu_dir)}"]
            if seed is not None:
                settings.append((SEED_KEY, seed))
                command += ["--set", f"{SEED_KEY}={seed}"]
            keep_series = any(all(dict(settings).get(k) == v for k, v in want.items()) for want in keep)
            specs.append(RunSpec(index, run_id, tuple(settings), tuple(command), str(run_dir),
                                 keep_series))
    return specs



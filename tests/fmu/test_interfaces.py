"""The built FMUs match the committed contract docs/interfaces.md exactly.

The document is parsed as Markdown, not regenerated: a change to an FMU's
variables (a new output, a renamed input, another unit or start value)
fails here until `subjugator interfaces` is run and the new contract is
committed.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import pytest
from fmpy import read_model_description

from subjugator.reports.interfaces import COLUMNS, FRAME_MEANINGS, NO_START, NO_UNIT, render
from subjugator.reports.interfaces3 import ADDED, COLUMNS3, NO_DIMENSIONS, TYPE_NAMES
from subjugator.paths import FMU3_DIRECTORY, FMU_DIRECTORY, REPO

DOCUMENT = REPO / "docs" / "interfaces.md"
BUILT = sorted(FMU_DIRECTORY.glob("*.fmu"))
BUILT3 = sorted(FMU3_DIRECTORY.glob("*.fmu"))
REGENERATE = "run `subjugator interfaces` and commit docs/interfaces.md"
#: Physical units of signals that have a direction, so the contract must give their frame.
DIRECTED_UNITS = {"m", "m/s", "m/s2", "rad", "rad/s", "rad/s2", "N"}


def parse_contract(text: str) -> tuple[dict[str, tuple[str, list[dict[str, str]]]], dict[str, list[dict[str, str]]]]:
    """modelIdentifier -> (role, rows) of the FMI 2.0 tables, and modelIdentifier -> rows
    of the FMI 3.0 forms' tables; each row maps a column name to its cell."""
    sections: dict[str, tuple[str, list[dict[str, str]]]] = {}
    forms3: dict[str, list[dict[str, str]]] = {}
    current: list[dict[str, str]] | None = None
    columns = COLUMNS
    for line in text.splitlines():
        heading = re.fullmatch(r"## (\w+): `(\w+)`", line.strip())
        if heading:
            role, identifier = heading.groups()
            assert identifier not in sections, f"{identifier} has two sections in {DOCUMENT}"
            current, columns = [], COLUMNS
            sections[identifier] = (role, current)
            continue
        if line.strip() == "### FMI 3.0 form" and current is not None:
            current, columns = [], COLUMNS3
            forms3[identifier] = current
            continue
        if current is None or not line.startswith("|"):
            continue
        cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip())[1:-1]]
        if cells == list(columns) or all(set(c) <= {"-"} for c in cells):
            continue
        assert len(cells) == len(columns), f"malformed contract row: {line}"
        row = dict(zip(columns, cells))
        row["name"] = row["name"].strip("`")
        row["meaning"] = row["meaning"].replace("\\|", "|")
        current.append(row)
    return sections, forms3


CONTRACT, FORMS3 = parse_contract(DOCUMENT.read_text())


def test_the_contract_has_every_role_and_the_fmus_are_built() -> None:
    roles = {role for role, _ in CONTRACT.values()}
    assert {"guidance", "controller", "plant", "estimator"} <= roles
    assert BUILT, f"no FMU in {FMU_DIRECTORY}: run `subjugator build`"
    assert {p.stem for p in BUILT} == set(CONTRACT), (
        f"built FMUs {sorted(p.stem for p in BUILT)} differ from the contract's "
        f"{sorted(CONTRACT)}: {REGENERATE}")


def test_every_row_is_well_formed() -> None:
    for identifier, (_, rows) in CONTRACT.items():
        assert rows, f"{identifier} lists no variable"
        for row in rows:
            where = f"{identifier}.{row['name']}"
            assert row["frame"] in FRAME_MEANINGS, f"{where}: unknown frame {row['frame']!r}"
            assert row["meaning"], f"{where}: no meaning"
            if row["causality"] in ("input", "output") and row["unit"] in DIRECTED_UNITS:
                assert row["frame"] != "none", f"{where}: a {row['unit']} signal needs a frame"
            if row["causality"] == "output":
                assert row["start"] == NO_START, f"{where}: an output has no start value"


@pytest.mark.parametrize("path", BUILT, ids=[p.stem for p in BUILT])
def test_built_fmu_matches_the_contract(path: Path) -> None:
    md = read_model_description(str(path), validate=False)
    identifier = md.coSimulation.modelIdentifier
    assert identifier in CONTRACT, f"{path.name}: {identifier} is not in the contract: {REGENERATE}"
    rows = {r["name"]: r for r in CONTRACT[identifier][1]}
    actual = {v.name: v for v in md.modelVariables}
    missing, extra = sorted(set(rows) - set(actual)), sorted(set(actual) - set(rows))
    assert not missing and not extra, (
        f"{identifier}: in the contract but not the FMU {missing}; in the FMU but not the "
        f"contract {extra}: {REGENERATE}")
    problems = []
    for name, variable in actual.items():
        row = rows[name]
        found = {"causality": variable.causality, "variability": variable.variability,
                 "type": variable.type, "unit": variable.unit or NO_UNIT,
                 "meaning": variable.description or ""}
        for column, value in found.items():
            if row[column] != value:
                problems.append(f"{name}.{column}: contract {row[column]!r}, FMU {value!r}")
        if row["start"] == NO_START or variable.start is None:
            if (row["start"] == NO_START) != (variable.start is None):
                problems.append(f"{name}.start: contract {row['start']!r}, FMU {variable.start!r}")
        elif variable.type in ("String", "Boolean"):
            if row["start"] != (f'"{variable.start}"' if variable.type == "String" else variable.start):
                problems.append(f"{name}.start: contract {row['start']}, FMU {variable.start!r}")
        elif not math.isclose(float(row["start"]), float(variable.start), rel_tol=1e-14, abs_tol=0.0):
            problems.append(f"{name}.start: contract {row['start']}, FMU {variable.start}")
    assert not problems, f"{identifier} differs from docs/interfaces.md ({REGENERATE}):\n  " + \
        "\n  ".join(problems)


def test_the_document_is_what_subjugator_interfaces_writes() -> None:
    assert DOCUMENT.read_text() == render(), f"docs/interfaces.md is not current: {REGENERATE}"


@pytest.mark.parametrize("path", BUILT3, ids=[p.stem for p in BUILT3])
def test_built_fmi3_fmu_matches_the_contract(path: Path) -> None:
    """Every variable of the FMI 3.0 FMU is its FMI 2.0 row in FMI 3.0's type, ``time``,
    or a row of its FMI 3.0 form, with that causality, type, dimensions, unit and
    meaning; every FMI 2.0 row is there, or replaced by one of those arrays."""
    md = read_model_description(str(path), validate=False)
    identifier = md.coSimulation.modelIdentifier
    rows2 = {r["name"]: r for r in CONTRACT[identifier][1]}
    rows3 = {r["name"]: r for r in FORMS3.get(identifier, [])}
    replaced = {n.strip("`") for r in rows3.values() if r["replaces"] != ADDED for n in r["replaces"].split(", ")}
    problems = []
    for variable in md.modelVariables:
        if variable.causality == "independent":
            if variable.name != "time":
                problems.append(f"{variable.name}: an independent variable other than time")
        elif variable.name in rows3:
            row = rows3[variable.name]
            dimensions = " x ".join(str(d.start) for d in variable.dimensions) or NO_DIMENSIONS
            found = {"causality": variable.causality, "type": variable.type, "dimensions": dimensions,
                     "unit": ("s" if variable.type == "Clock" else variable.unit) or NO_UNIT}
            problems += [f"{variable.name}.{c}: contract {row[c]!r}, FMU {v!r}" for c, v in found.items()
                         if row[c] != v]
            if not row["meaning"].startswith(variable.description or ""):
                problems.append(f"{variable.name}.meaning: contract {row['meaning']!r}, FMU {variable.description!r}")
        elif variable.name in rows2 and variable.name not in replaced:
            row = rows2[variable.name]
            if (variable.causality, variable.type) != (row["causality"], TYPE_NAMES[row["type"]]):
                problems.append(f"{variable.name}: contract {row['causality']} {row['type']}, "
                                f"FMU {variable.causality} {variable.type}")
        else:
            problems.append(f"{variable.name}: in the FMU but not the contract")
    present = {v.name for v in md.modelVariables}
    problems += [f"{name}: in the contract but not the FMU" for name in rows2 if name not in present | replaced]
    assert not problems, f"{identifier}'s FMI 3.0 form differs from docs/interfaces.md ({REGENERATE}):\n  " + \
        "\n  ".join(problems)

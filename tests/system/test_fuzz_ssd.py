"""Fuzzing the system-file reader and the pre-load validation.

Mutants of systems/paper.ssd (bit flips, truncations, deleted and duplicated
elements and attributes, changed attribute values), a fixed number of each
from a fixed seed, go through read_ssd and CoSimulation.prepare (every check
that runs before an FMU is instantiated).  Each must either be refused with
a SystemFileError whose text is one line, or parse into a system that
passes the checks; any other exception, or a mutant that takes longer than
MUTANT_BUDGET_S, fails the test.  The FMUs' model descriptions are read once
(a cached FmuInstance) so that hundreds of mutants take seconds.
"""
from __future__ import annotations

import random
import re
import time
from collections import Counter
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

import subjugator.engine.cosimulation as master
from subjugator.errors import ConfigurationError
from subjugator.engine.cosimulation import CoSimulation
from subjugator.ssp import NAMESPACES, read_ssd
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM

SEED = 20240607
#: Mutants per kind; with 7 kinds about 1000 in all, a few seconds.
PER_KIND = 150
MUTANT_BUDGET_S = 2.0
KINDS = ("bit_flip", "truncate", "delete_element", "duplicate_element", "delete_attribute",
         "duplicate_attribute", "change_attribute")


def _original(directory: Path) -> bytes:
    """paper.ssd with absolute FMU paths, so that mutants can live in tmp."""
    text = PAPER_SYSTEM.read_text(encoding="utf-8")
    return re.sub(r'source="\.\./build/fmus/', f'source="{FMU_DIRECTORY}/', text).encode("utf-8")


def _mutate(original: bytes, kind: str, rng: random.Random) -> bytes:
    if kind == "bit_flip":
        data = bytearray(original)
        for _ in range(rng.randint(1, 4)):
            position = rng.randrange(len(data))
            data[position] ^= 1 << rng.randrange(8)
        return bytes(data)
    if kind == "truncate":
        return original[:rng.randrange(len(original))]
    if kind == "duplicate_attribute":        # textual: XML forbids it, the parser must refuse
        matches = list(re.finditer(rb' (\w+)="[^"]*"', original))
        m = rng.choice(matches)
        return original[:m.end()] + m.group(0) + original[m.end():]
    for prefix, uri in NAMESPACES.items():
        ET.register_namespace(prefix, uri)
    root = ET.fromstring(original)
    parents = [(parent, child) for parent in root.iter() for child in parent]
    if kind == "delete_element":
        parent, child = rng.choice(parents)
        parent.remove(child)
    elif kind == "duplicate_element":
        parent, child = rng.choice(parents)
        parent.insert(list(parent).index(child), ET.fromstring(ET.tostring(child)))
    else:
        element = rng.choice([e for e in root.iter() if e.attrib])
        name = rng.choice(sorted(element.attrib))
        if kind == "delete_attribute":
            del element.attrib[name]
        else:
            element.set(name, rng.choice(["", "0", "-1", "nan", "inf", "1e400", "x", "Integer",
                                          "input", "output", "plant", "controller", "f_xL", "u",
                                          element.get(name) + "_", "/nonexistent.fmu"]))
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


@pytest.fixture(scope="module")
def cached_fmu_instances():
    """FmuInstance reads and unzips an FMU; do it once per (component, FMU)."""
    cache: dict[tuple[str, str], master.FmuInstance] = {}
    real = master.FmuInstance

    def cached(name: str, path: Path) -> master.FmuInstance:
        key = (name, str(Path(path).resolve()))
        if key not in cache:
            cache[key] = real(name, path)
            cache[key].release = lambda: False      # kept for the next system file
        return cache[key]

    master.FmuInstance = cached
    yield cache
    master.FmuInstance = real


def _check(path: Path, tmp: Path) -> str:
    """'refused' or 'valid'; anything else propagates and fails the test."""
    try:
        system = read_ssd(path)
        CoSimulation(system).prepare()
    except ConfigurationError as error:
        assert "\n" not in str(error) and str(error), repr(error)
        return "refused"
    return "valid"


def test_mutated_system_files_are_refused_cleanly_or_parsed(tmp_path: Path, cached_fmu_instances) -> None:
    original = _original(tmp_path)
    (tmp_path / "original.ssd").write_bytes(original)
    assert _check(tmp_path / "original.ssd", tmp_path) == "valid"
    rng = random.Random(SEED)
    outcomes: Counter = Counter()
    started = time.perf_counter()
    for kind in KINDS:
        for index in range(PER_KIND):
            path = tmp_path / f"{kind}_{index}.ssd"
            path.write_bytes(_mutate(original, kind, rng))
            begin = time.perf_counter()
            try:
                outcome = _check(path, tmp_path)
            except Exception as error:  # the point of the test: name the mutant that broke it
                raise AssertionError(f"{path.name}: {type(error).__name__}: {error}") from error
            assert time.perf_counter() - begin < MUTANT_BUDGET_S, f"{path.name} took too long"
            outcomes[kind, outcome] += 1
            if outcome == "refused":
                path.unlink()
    elapsed = time.perf_counter() - started
    print(dict(outcomes), f"{elapsed:.1f} s")
    # The mutations must bite: most kinds are refused often, and some mutants stay valid.
    for kind in ("bit_flip", "truncate", "duplicate_attribute", "duplicate_element", "delete_element"):
        assert outcomes[kind, "refused"] >= PER_KIND // 4, outcomes
    assert outcomes["duplicate_attribute", "refused"] == PER_KIND, outcomes
    assert sum(n for (_, outcome), n in outcomes.items() if outcome == "valid") > 0, outcomes
    assert elapsed < 20.0

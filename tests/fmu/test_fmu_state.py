"""get/set FMU state restores the whole model: roll back, replay, compare bit for bit.

Each FMU runs in its own subprocess (this file is also the driver script),
because a process that loads and frees several pythonfmu FMUs can crash at
exit.  The driver steps an FMU with a fixed pseudo-random input sequence,
saves the state after SAVE_AT steps, steps on, then (a) restores the state
with fmi2SetFMUstate and replays the same inputs, (b) does the same through
fmi2SerializeFMUstate / fmi2DeSerializeFMUstate, and (c) deserialises the
saved bytes into a fresh instance in another process (the way a saved state
reaches a new run; before orchestration/build/fmus.py's shim worked around
pythonfmu's namespace bug, a second fmi2Instantiate of one FMU in one
process failed).  Every replayed output must equal the
first pass exactly: a state that missed the plant's integrator or RNG, or the
EKF's estimate or covariance, would give different numbers.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from subjugator.catalog import FMU_SOURCES, model_class
from subjugator.paths import FMU_DIRECTORY, REPO

#: Every catalogued FMU whose class supports get/set FMU state, and those that declare it
#: unsupported (canGetAndSetFMUstate="false"): a new FMU is covered by one or the other.
STATEFUL = [s.model_identifier for s in FMU_SOURCES if model_class(s.model_identifier).supports_fmu_state]
STATELESS = [s.model_identifier for s in FMU_SOURCES if not model_class(s.model_identifier).supports_fmu_state]
#: Saved at 1.5 s, run to 3 s: long enough for a 1 Hz sensor with 1 s of latency to deliver a
#: ping sent before the save after it.
SAVE_AT, TOTAL, STEP = 30, 60, 0.05


#: An estimator's counters of the position fixes (USBL, LBL, GPS).
POSITION_FIX_COUNTERS = ("count_usbl", "count_lbl", "count_gps")


def _drive(path: str, state_file: str, mode: str) -> dict:
    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(path)
    # Unzipped beside the state file, in the test's own tmp_path, which pytest removes.
    directory = extract(path, unzipdir=tempfile.mkdtemp(prefix="state_", dir=Path(state_file).parent))
    inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Real"]
    integer_inputs = [v for v in md.modelVariables if v.causality == "input" and v.type == "Integer"]
    outputs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    counters = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == "Integer"]
    in_refs = [v.valueReference for v in inputs]
    integer_refs = [v.valueReference for v in integer_inputs]
    # Small inputs near the vehicle's operating point: forces of tens of N,
    # states and measurements of order 0.1, so that no FMU refuses them.
    scale = [50.0 if v.name.startswith("f_") else 0.1 for v in inputs]
    rng = np.random.default_rng(7)
    sequence = [list(rng.standard_normal(len(inputs)) * scale) for _ in range(TOTAL)]
    # A measurement's time stamp (``*_time``) is the time it was taken: the step's start.
    for k, row in enumerate(sequence):
        for i, v in enumerate(inputs):
            if v.name.endswith("_time"):
                row[i] = k * STEP
    # Integer inputs (sample counters, flags) within their declared range: a counter that
    # rises now and then (a new sample at some steps only), a flag that changes.
    integer_sequence = [[_integer_input(v, k, rng) for v in integer_inputs] for k in range(TOTAL)]
    # No position fix reaches an estimator: random ranges and bearings to beacons tens of
    # metres away are no fix, and its delayed-fusion store is not part of its FMU state
    # (a fix pending at a restore is fused on arrival), which this test would not show.
    for i, v in enumerate(integer_inputs):
        if v.name in POSITION_FIX_COUNTERS:
            for row in integer_sequence:
                row[i] = 0

    def make(name: str) -> FMU2Slave:
        slave = FMU2Slave(guid=md.guid, unzipDirectory=directory,
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        return slave

    def run(slave: FMU2Slave, first: int, last: int) -> list[list[float]]:
        rows = []
        for k in range(first, last):
            if in_refs:
                slave.setReal(in_refs, sequence[k])
            if integer_refs:
                slave.setInteger(integer_refs, integer_sequence[k])
            slave.doStep(k * STEP, STEP)
            rows.append(slave.getReal(outputs) + (slave.getInteger(counters) if counters else []))
        return rows

    slave = make(mode)
    if mode == "other":               # a different history, then the saved state of the first process
        run(slave, 0, 3)
        slave.setFMUstate(slave.deSerializeFMUstate(Path(state_file).read_bytes()))
        return {"replay_other": run(slave, SAVE_AT, TOTAL)}
    run(slave, 0, SAVE_AT)
    state = slave.getFMUstate()
    Path(state_file).write_bytes(slave.serializeFMUstate(state))
    reference = run(slave, SAVE_AT, TOTAL)
    slave.setFMUstate(state)
    replay = run(slave, SAVE_AT, TOTAL)
    slave.setFMUstate(slave.deSerializeFMUstate(Path(state_file).read_bytes()))
    replay_serialized = run(slave, SAVE_AT, TOTAL)
    slave.freeFMUstate(state)
    return {"flag": md.coSimulation.canGetAndSetFMUstate, "reference": reference, "replay": replay,
            "replay_serialized": replay_serialized, "changes": reference[0] != reference[-1]}


def _integer_input(variable, k: int, rng) -> int:
    """Input ``variable``'s value at step k: in [min, max] when both are declared (a flag,
    drawn), else counting up from its minimum by one at about every other step."""
    low = int(variable.min) if variable.min is not None else 0
    if variable.max is not None:
        return int(rng.integers(low, int(variable.max) + 1))
    return low + k // 2 + int(rng.integers(0, 2))


def _run_driver(identifier: str, state_file: Path, mode: str) -> dict:
    done = subprocess.run([sys.executable, __file__, str(FMU_DIRECTORY / f"{identifier}.fmu"), str(state_file), mode],
                          capture_output=True, text=True, timeout=60, cwd=REPO)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("identifier", STATEFUL)
def test_rollback_and_replay_is_bit_identical(identifier: str, tmp_path: Path) -> None:
    result = _run_driver(identifier, tmp_path / "state.json", "first")
    assert result["flag"] is True
    assert result["changes"], "the outputs must move, or the comparison proves nothing"
    assert result["replay"] == result["reference"]
    assert result["replay_serialized"] == result["reference"]
    other = _run_driver(identifier, tmp_path / "state.json", "other")
    assert other["replay_other"] == result["reference"]


def test_the_catalogue_has_fmus_with_state() -> None:
    assert STATEFUL, "no catalogued FMU supports FMU state: the round trip tests nothing"


@pytest.mark.parametrize("identifier", STATELESS)
def test_an_fmu_without_state_declares_it_unsupported(identifier: str) -> None:
    from fmpy import read_model_description
    md = read_model_description(str(FMU_DIRECTORY / f"{identifier}.fmu"))
    assert md.coSimulation.canGetAndSetFMUstate is False
    assert md.coSimulation.canSerializeFMUstate is False


if __name__ == "__main__":
    print(json.dumps(_drive(*sys.argv[1:4])), flush=True)
    os._exit(0)   # pythonfmu may corrupt the heap while finalising at exit (tests/helpers.py)

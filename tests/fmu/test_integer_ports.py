"""Integer values through fmpy (orchestration/engine/fmu_instance.py): the plant FMU's counters
arrive in the master's vector exactly, and an Integer written from that vector reaches the FMU.

Each check runs in its own process (this file is the driver), as FMUs are loaded once per process.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np

from subjugator.paths import FMU_DIRECTORY, REPO

STEPS = 30


def _drive(seed_through_port: bool) -> dict:
    from subjugator.engine.fmu_instance import FmuInstance
    unit = FmuInstance("plant", FMU_DIRECTORY / "SubjugatorPlant.fmu")
    unit.instantiate()
    latest = np.zeros(len(unit.output_names) + 1)
    latest[-1] = 7.0                                        # the "source" of the Integer written below
    inputs = [("seed", len(latest) - 1)] if seed_through_port else []
    unit.connect(latest, slice(0, len(unit.output_names)), inputs)
    if seed_through_port:
        unit.write_inputs()                                 # fmi2SetInteger from the vector
    else:
        unit.set_value("seed", 7)
    unit.initialize(0.0, 1.0)
    unit.read_outputs()
    rows = []
    for k in range(STEPS):
        unit.step(k * 0.01, 0.01)
        unit.read_outputs()
        rows.append(latest[:-1].tolist())
    names = unit.output_names
    unit.release()
    return {"names": names, "rows": rows, "integers": unit.integer_output_names}


def _run(mode: str) -> dict:
    environment = {**os.environ, "PYTHONPATH": str(REPO)}      # this checkout's engine, not an installed one
    done = subprocess.run([sys.executable, __file__, mode], capture_output=True, text=True, timeout=120, cwd=REPO,
                          env=environment)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_counters_arrive_exactly_and_an_integer_input_reaches_the_fmu() -> None:
    by_port, by_set = _run("port"), _run("set")
    names = by_set["names"]
    assert names[-7:] == by_set["integers"] == ["dvl_valid", "count_heave", "count_gyro", "count_depth",
                                                "count_tilt", "count_compass", "count_dvl"]
    counts = np.array(by_set["rows"])[:, names.index("count_gyro")]
    assert counts.tolist() == list(range(1, STEPS + 1))
    assert by_port["rows"] == by_set["rows"]               # seed 7 either way: the same noise


if __name__ == "__main__":
    print(json.dumps(_drive(sys.argv[1] == "port")))

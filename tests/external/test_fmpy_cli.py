"""The plant under fmpy's own command line, driven by the shipped input CSV.

Constant 50 N on both surge motors (inputs/plant_constant_surge.csv) is a
surge force F = 100 N (eq 14) and no moment.  Along a straight line eq 9
reduces to M u' = F - d u|u|, whose solution from rest is
u(t) = U tanh(t / T) and x(t) = (M / d) ln cosh(t / T), with the terminal
speed U = sqrt(F / d) and T = M / sqrt(F d); M is mass plus added mass.
"""
from __future__ import annotations

import csv
import math
import subprocess
import sys
from pathlib import Path

from fmpy import read_model_description

from subjugator.fmus.common.vehicle import NOMINAL, mass_matrix_diagonal
from helpers import assert_fmpy_finished
from subjugator.paths import FMU_DIRECTORY, REPO

PLANT = FMU_DIRECTORY / "SubjugatorPlant.fmu"
SURGE = REPO / "inputs" / "plant_constant_surge.csv"
#: 60 s of simulated time, about 100 time constants T (0.58 s): 2 s of wall time.
STOP_TIME = 60.0


def test_shipped_input_file_names_the_plant_inputs() -> None:
    with SURGE.open() as handle:
        header = next(csv.reader(handle))
    inputs = [v.name for v in read_model_description(str(PLANT), validate=False).modelVariables
              if v.causality == "input"]
    assert header == ["time"] + inputs


def test_constant_surge_reaches_the_closed_form(tmp_path: Path) -> None:
    out = tmp_path / "out.csv"
    done = subprocess.run([sys.executable, "-m", "fmpy.cli", "simulate", str(PLANT),
                           "--input-file", str(SURGE), "--output-file", str(out),
                           "--stop-time", str(STOP_TIME)],
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert_fmpy_finished(done, out)
    with out.open() as handle:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(handle)]
    assert math.isclose(rows[-1]["time"], STOP_TIME)

    force, drag = 100.0, NOMINAL.drag[0]
    mass = mass_matrix_diagonal(NOMINAL)[0]
    terminal = math.sqrt(force / drag)                   # about 0.70 m/s
    time_constant = mass / math.sqrt(force * drag)
    assert 0.5 < terminal < 1.0
    assert math.isclose(rows[-1]["u"], terminal, rel_tol=1e-6)
    for row in rows:
        t = row["time"]
        assert math.isclose(row["u"], terminal * math.tanh(t / time_constant), rel_tol=1e-6, abs_tol=1e-9)
        assert math.isclose(row["x"], mass / drag * math.log(math.cosh(t / time_constant)),
                            rel_tol=1e-6, abs_tol=1e-9)
    xs = [row["x"] for row in rows]
    assert all(b > a for a, b in zip(xs, xs[1:])), "x must grow at every output point"
    # Straight ahead: no sway, heave, rotation, or drift off the north axis.
    for name in ("v", "w", "p", "q", "r", "y", "z", "roll", "pitch", "yaw"):
        assert max(abs(row[name]) for row in rows) < 1e-12, name
    assert all(row["applied_f_xL"] == row["applied_f_xR"] == 50.0 for row in rows[1:])

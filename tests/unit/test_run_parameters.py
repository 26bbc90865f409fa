"""``subjugator run --parameters FILE.ssv``: the controller's and estimator's nominal model from
a parameter values file, the plant untouched, --set winning, and a bad file refused in one line."""
from __future__ import annotations

import json

from subjugator.cli.main import main
from subjugator.paths import SYSTEMS_DIRECTORY

REALISTIC = str(SYSTEMS_DIRECTORY / "realistic.ssd")
from subjugator.ssp.parameter_values import ParameterValue, write_ssv


def test_parameters_bind_the_nominal_model_only(tmp_path, capsys):
    ssv = tmp_path / "identified.ssv"
    write_ssv("identified", [ParameterValue("drag_u", 300.0, "kg/m", {"sigma": "5"}),
                             ParameterValue("added_mass_r", 6.5, "kg.m2", {"sigma": "0.1"}),
                             ParameterValue("linear_damping_u", 20.0, "N.s/m", {"sigma": "1"})], ssv)
    out = tmp_path / "run"
    main(["run", "--system", REALISTIC, "--parameters", str(ssv), "--set", "estimator.drag_u=310",
          "--stop-time", "0.5", "--no-plots", "--tracking-bound", "inf", "--out", str(out)])
    bound = json.loads((out / "metrics.json").read_text())["provenance"]["parameters"]
    assert bound["controller.drag_u"] == "300.0" and bound["estimator.drag_u"] == "310"
    assert bound["controller.added_mass_r"] == "6.5"
    assert not any(name.startswith("plant.") for name in bound)
    assert "not applied: linear_damping_u" in capsys.readouterr().err


def test_a_file_that_is_not_ssv_is_refused_in_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.ssv"
    bad.write_text("<notssv/>", encoding="utf-8")
    assert main(["run", "--system", REALISTIC, "--parameters", str(bad), "--stop-time", "0.1", "--no-plots",
                 "--out", str(tmp_path / "run")]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "not ssv:ParameterSet" in error[0]

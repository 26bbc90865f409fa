"""The scenario library (orchestration/studies/scenarios/library.toml): it covers the
envelope the evaluation claims, its sets are disjoint, bad entries are one clear line,
and the tuning code reads the tuning set alone."""
from __future__ import annotations

import ast
import inspect
import math

import numpy as np
import pytest

from subjugator.errors import ConfigurationError
from subjugator.studies import scenarios, tuning
from subjugator.studies.scenarios import GUIDANCE, HELD_OUT, TUNING, load, scenario_set
from subjugator.studies.study import StudyOptions

pytestmark = pytest.mark.unit


def _parameter(s, name, default=0.0):
    return dict(s.parameters).get(name, default)


def test_the_library_covers_the_envelope():
    library = load()
    scales = {_parameter(s, "plant.hydro_scale", 1.0) for s in library}
    assert min(scales) == 0.5 and max(scales) == 4.0
    currents = [math.hypot(_parameter(s, "plant.current_north"), _parameter(s, "plant.current_east")) for s in library]
    assert 0.0 in currents and max(currents) == pytest.approx(0.3)
    assert any(_parameter(s, "plant.current_gm_std") > 0 for s in library)             # Gauss-Markov
    assert any(_parameter(s, "plant.current_gm_std") == 0 and c > 0 for s, c in zip(library, currents))  # constant
    assert {_parameter(s, "plant.mass", None) is not None for s in library} == {True, False}
    assert any(_parameter(s, "plant.buoyancy_ratio", 1.0) > 1.0 for s in library)
    assert any(_parameter(s, "plant.buoyancy_ratio", 1.0) < 1.0 for s in library)
    assert any(s.initial for s in library)
    assert any(any(k.endswith(".dropout") or k.startswith("plant.dropout_") for k, _ in s.parameters) for s in library)
    assert {s.guidance for s in library} == set(GUIDANCE)                               # every mission


def test_sets_are_disjoint_and_both_used():
    tuning_names = {s.name for s in scenario_set(TUNING)}
    held_out = {s.name for s in scenario_set(HELD_OUT)}
    assert tuning_names and held_out and not tuning_names & held_out
    assert tuning_names | held_out == {s.name for s in load()}


@pytest.mark.parametrize("text, message", [
    ('[[scenario]]\nname = "a"\nset = "train"\nguidance = "circle"\nplant = "paper"\nduration_s = 1.0\n',
     "set = 'train'"),
    ('[[scenario]]\nname = "a"\nset = "tuning"\nguidance = "circle"\nplant = "paper"\nduration_s = -1\n',
     "duration_s = -1"),
    ('[[scenario]]\nname = "a"\nset = "tuning"\nguidance = "circle"\nplant = "paper"\nduration_s = 1\n'
     '[scenario.initial]\nheading = 1.0\n', "initial 'heading' is no state"),
    ('[[scenario]]\nname = "a"\nset = "tuning"\nguidance = "circle"\nplant = "paper"\nduration_s = 1\ncolour = 1\n',
     "unknown field 'colour'"),
])
def test_a_malformed_scenario_is_one_line(tmp_path, text, message):
    path = tmp_path / "library.toml"
    path.write_text(text)
    with pytest.raises(ConfigurationError) as caught:
        load(path)
    assert message in str(caught.value) and "\n" not in str(caught.value)


def test_tuning_code_names_no_set_but_the_tuning_one():
    tree = ast.parse(inspect.getsource(tuning))
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)} | {
        a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    assert "TUNING" in names and "scenario_set" in names
    assert not names & {"HELD_OUT", "load", "LIBRARY"}
    strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    assert "held_out" not in strings


def test_tuning_runs_are_planned_on_tuning_scenarios_only(monkeypatch):
    asked = []
    real = scenarios.scenario_set

    def spy(name, *args, **kwargs):
        asked.append(name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(tuning, "scenario_set", spy)
    batch = tuning.TuningBatch(tuning.TARGETS["smc"], {"controller.phi_u": 0.3}, seeds=2, stop_time=5.0)
    options = StudyOptions()
    planned = [run for case in batch.cases(options) for run in batch.runs(case, options)]
    held_out = {s.name for s in real(HELD_OUT)}
    used = {dict(run.spec.settings)["scenario"] for run in planned}
    assert asked == [TUNING]
    assert used == {s.name for s in real(TUNING)} and not used & held_out
    assert all(("controller.phi_u", 0.3) in run.spec.parameters for run in planned)


def test_the_realistic_noise_is_tuned_under_every_controller_and_scored_per_controller():
    """adaptive_realistic's objective is the mean over (scenario, controller) of the share
    of instants each 20-run ensemble's NEES is inside its band: one controller's
    ensemble, inside all the time, does not make up for another's, outside it."""
    from subjugator.reports.consistency import NEES_DIM
    target = tuning.TARGETS["adaptive_realistic"]
    batch = tuning.TuningBatch(target, {"estimator.process_noise_scale": 0.5}, seeds=2, stop_time=5.0)
    options = StudyOptions()
    planned = [run for case in batch.cases(options) for run in batch.runs(case, options)]
    assert {dict(run.spec.settings)["candidate"] for run in planned} == {"smc+adaptive", "pd+adaptive",
                                                                         "flpd+adaptive"}
    assert len(planned) == 3 * 2 * len(target.scenarios())
    consistent = [np.full(50, float(NEES_DIM))] * 20
    overconfident = [np.full(50, 100.0)] * 20
    scores = {"s smc+adaptive": {"metrics": [{}], "nees": consistent},
              "s pd+adaptive": {"metrics": [{}], "nees": overconfident}}
    assert tuning.objective_value(target, scores, None) == pytest.approx(0.5)

"""A refusal is one short line naming the closest valid names (the full list behind
--list-parameters), and every refusal leaves the output folder as it was: nothing is
written for a run refused before it starts."""
from __future__ import annotations

from pathlib import Path

from helpers import subjugator

#: Longest refusal line accepted: one terminal line or two, never the whole list.
SHORT = 300


def _refused(out: Path, *args: str) -> str:
    done = subjugator("run", "--stop-time", "1", "--no-plots", "--out", str(out), *args)
    assert done.returncode == 2, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and len(lines[0]) <= SHORT and "Traceback" not in done.stderr, done.stderr
    assert not out.exists(), f"a refused run wrote {sorted(p.name for p in out.iterdir())}"
    return lines[0]


def test_a_misspelt_parameter_gets_its_closest_names(tmp_path: Path) -> None:
    line = _refused(tmp_path / "misspelt", "--set", "plant.hydroscale=2")
    assert line == ("subjugator run: parameter plant.hydroscale: plant has no parameter 'hydroscale'; "
                    "closest: hydro_scale, drag_scale_w, drag_scale_v (every name: subjugator run "
                    "--list-parameters)")


def test_a_parameter_without_its_component_points_to_it(tmp_path: Path) -> None:
    line = _refused(tmp_path / "bare", "--set", "hydro_scale=1")
    assert line == ("subjugator run: parameter hydro_scale: no component 'hydro_scale'; a parameter is "
                    "COMPONENT.VARIABLE: closest: plant.hydro_scale (every name: subjugator run "
                    "--list-parameters)")


def test_an_unknown_component_lists_the_components(tmp_path: Path) -> None:
    line = _refused(tmp_path / "boat", "--set", "boat.mass=30")
    assert line == ("subjugator run: parameter boat.mass: no component 'boat'; components are guidance, "
                    "controller, plant, estimator")


def test_a_replacement_of_no_component_lists_the_components(tmp_path: Path) -> None:
    line = _refused(tmp_path / "replace", "--replace", "controler=pd")
    assert line == ("subjugator run: replacement controler: no component of the system has that name; "
                    "closest: controller; components are guidance, controller, plant, estimator")


def test_every_refusal_before_running_writes_nothing(tmp_path: Path) -> None:
    garbage = tmp_path / "garbage.ssd"
    garbage.write_text("not XML\n")
    cases = {"unparsable": ("--set", "plant.hydro_scale=big"), "system": ("--system", str(garbage)),
             "bound": ("--bound", "plant.depth=3"), "record": ("--record", "plant.depth"),
             "interval": ("--output-interval", "0.015"), "connected": ("--set", "plant.f_xL=5")}
    for name, args in cases.items():
        _refused(tmp_path / name, *args)


def test_list_parameters_names_every_settable_parameter_with_its_unit(tmp_path: Path) -> None:
    done = subjugator("run", "--list-parameters")
    assert done.returncode == 0, done.stderr
    rows = {line.split("\t")[0]: line.split("\t") for line in done.stdout.splitlines()[1:]}
    assert rows["plant.hydro_scale"][1:3] == ["Real", "1.0"]
    assert rows["plant.mass"][3] == "kg" and rows["plant.seed"][1] == "Integer"
    assert "controller.phi_u" in rows and "plant.f_xL" not in rows          # connected inputs are not settable
    with_pd = subjugator("run", "--replace", "controller=pd", "--list-parameters")
    assert with_pd.returncode == 0 and "controller.kp_u\t" in with_pd.stdout


def test_an_unknown_signal_gets_its_closest_names(tmp_path: Path) -> None:
    line = _refused(tmp_path / "bound", "--bound", "plant.pich=1")
    assert line == ("subjugator run: bound plant.pich: no such signal; closest: plant.pitch, plant.p, "
                    "plant.pitch_meas (every signal: subjugator run --list-signals)")
    line = _refused(tmp_path / "record", "--record", "plant.depth,plant.x")
    assert line.startswith("subjugator run: record plant.depth: no such signal; closest: ") and \
        line.endswith(" (every signal: subjugator run --list-signals)")
    done = subjugator("run", "--list-signals")
    assert done.returncode == 0, done.stderr
    rows = {line.split("\t")[0]: line.split("\t") for line in done.stdout.splitlines()[1:]}
    assert rows["plant.pitch"][1:3] == ["Real", "rad"] and "estimator.P_yaw" in rows


def test_a_sweep_with_a_misspelt_grid_name_gets_one_short_line(tmp_path: Path) -> None:
    done = subjugator("sweep", "--grid", "plant.hydroscale=1,2", "--stop-time", "1", "--out", str(tmp_path / "s"))
    assert done.returncode == 2
    lines = done.stderr.splitlines()
    assert len(lines) == 1 and len(lines[0]) <= SHORT and "closest: hydro_scale" in lines[0], done.stderr


def test_check_makes_the_checks_of_a_run_and_writes_nothing(tmp_path: Path) -> None:
    done = subjugator("run", "--stop-time", "1", "--check", "--out", str(tmp_path / "checked"))
    assert done.returncode == 0 and done.stdout.strip() == "the run can start: 4 components, 1 s at 0.01 s", \
        done.stdout + done.stderr
    assert not (tmp_path / "checked").exists()
    refused = subjugator("run", "--set", "plant.hydroscale=2", "--check", "--out", str(tmp_path / "refused"))
    assert refused.returncode == 2 and "closest: hydro_scale" in refused.stderr

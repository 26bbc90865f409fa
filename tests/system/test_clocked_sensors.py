"""The clocked sensors: the DVL and the depth sensor as FMI 3.0 FMUs with a periodic input
clock (fmus/sensor/clocked_sensor_fmu.py), which our master ticks in event mode, run in
the dvl system in place of their sampled-and-held FMI 2.0 forms.  The run is the same:
each form samples the same inputs at the same instants with the same random draws."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from subjugator.api import load_system
from subjugator.engine import CoSimulation, Fmi3Options

STOP_TIME = 20.0
#: Each clocked sensor: its file name, its clock and the period it ticks at in the dvl system.
CLOCKED = {"dvl": ("SubjugatorDVL.fmu", "dvl_clock", 0.2), "depth": ("SubjugatorDepth.fmu", "depth_clock", 0.1)}


def run(replacements: dict[str, Path] | None = None, fmi3: Fmi3Options = Fmi3Options(),
        parameters: dict[str, object] | None = None, start_time: float = 0.0,
        stop_time: float = STOP_TIME) -> tuple[CoSimulation, object]:
    system = dataclasses.replace(load_system("dvl"), start_time=start_time)
    simulation = CoSimulation(system, replacements=replacements, stop_time=stop_time, fmi3=fmi3,
                              parameters=parameters)
    return simulation, simulation.run()


@pytest.fixture(scope="module")
def sampled_and_held(fmu_directory):
    """The dvl system as its file has it: every sensor an FMI 2.0 FMU."""
    _, result = run()
    assert result.ok, result.error
    return result


def clocked_forms(fmu3_directory: Path) -> dict[str, Path]:
    return {name: fmu3_directory / file for name, (file, _, _) in CLOCKED.items()}


@pytest.mark.parametrize("name", sorted(CLOCKED))
def test_the_fmi3_form_has_a_fixed_periodic_input_clock_that_clocks_its_outputs(fmu3_directory, name: str) -> None:
    file, clock_name, _ = CLOCKED[name]
    description = read_model_description(str(fmu3_directory / file), validate=True)
    assert description.coSimulation.hasEventMode
    clock = next(v for v in description.modelVariables if v.type == "Clock")
    assert (clock.name, clock.causality, clock.intervalVariability) == (clock_name, "input", "fixed")
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    assert outputs and all(v.clocks == [clock] and v.variability == "discrete" for v in outputs)


def test_the_dvl_system_with_clocked_sensors_runs_as_the_sampled_and_held_one(fmu3_directory,
                                                                             sampled_and_held) -> None:
    """Every column of every step, the estimator's included, equal to the bit; the master
    ticked each sensor's clock at every period, and only there did its outputs change."""
    simulation, clocked = run(clocked_forms(fmu3_directory))
    assert clocked.ok, clocked.error
    assert clocked.columns == sampled_and_held.columns
    assert np.array_equal(clocked.data, sampled_and_held.data)
    times = clocked.column("time")
    for name, (_, _, period) in CLOCKED.items():
        unit = simulation.units[name]
        assert unit.ticks == round(STOP_TIME / period), name
        changed = np.flatnonzero(np.any(np.diff(np.column_stack(
            [clocked.column(f"{name}.{output}") for output in unit.output_names]), axis=0) != 0, axis=1)) + 1
        phase = times[changed] / period
        assert changed.size > 0 and np.allclose(phase, np.round(phase), atol=1e-9), name


def test_the_clocks_tick_from_the_start_time(fmu3_directory) -> None:
    """A run that starts at 0.05 s, off both sensors' period grids: each clock's first tick
    is its shift (one period) after the start time (FMI 3.0, t_0 = t_start + T_shift), where
    the sampled-and-held forms sample too, so the runs are again equal to the bit."""
    start, stop = 0.05, 4.05
    _, held = run(start_time=start, stop_time=stop)
    simulation, clocked = run(clocked_forms(fmu3_directory), start_time=start, stop_time=stop)
    assert held.ok and clocked.ok, (held.error, clocked.error)
    assert np.array_equal(clocked.data, held.data)
    times = clocked.column("time")
    for name, (_, _, period) in CLOCKED.items():
        assert simulation.units[name].ticks == round((stop - start) / period), name
        stamps = clocked.column(f"{name}.{name}_time")
        changed = np.flatnonzero(np.diff(stamps) != 0) + 1
        phase = (times[changed] - start) / period
        assert changed.size > 0 and np.allclose(phase, np.round(phase), atol=1e-9), name
        assert np.allclose(stamps[changed], times[changed]), name


@pytest.mark.parametrize("name", sorted(CLOCKED))
def test_the_clocked_forms_sample_and_hold_under_a_host_without_event_mode(fmu_directory, fmu3_directory,
                                                                          name: str) -> None:
    """fmpy's simulate_fmu instantiates without event mode and ticks no clock: the FMI 3.0
    form then samples in its steps, as its FMI 2.0 form does, every output equal to the bit."""
    file, _, period = CLOCKED[name]
    inputs = np.array([(0.0, 0.5, 0.1, -0.05, 2.0)],
                      dtype=[("time", float), ("u", float), ("v", float), ("w", float), ("z", float)])
    inputs = inputs[["time", *[n for n in ("u", "v", "w", "z") if n in
                               [v.name for v in read_model_description(str(fmu_directory / file)).modelVariables
                                if v.causality == "input"]]]]
    runs = [simulate_fmu(str(directory / file), stop_time=2.0, step_size=0.01, output_interval=0.01,
                         input=inputs) for directory in (fmu_directory, fmu3_directory)]
    names = [n for n in runs[0].dtype.names if n != "time"]
    assert runs[1].dtype.names == runs[0].dtype.names
    for output in names:
        assert np.array_equal(runs[0][output], runs[1][output]), output
    counter = next(n for n in names if n.startswith("count_"))
    assert runs[1][counter][-1] == round(2.0 / period)


def test_a_clocked_sensor_with_no_period_is_refused_in_one_line(fmu3_directory) -> None:
    _, result = run(clocked_forms(fmu3_directory), parameters={"dvl.period": 0.0})
    assert not result.ok
    text = str(result.error)
    assert "dvl" in text and "dvl_clock" in text and "interval 0.0 s" in text and "\n" not in text

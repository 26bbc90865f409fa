"""The USBL as a clocked FMI 3.0 FMU: its clock ticks at the instants its fixes are
published, every period from start + period + latency (fmus/sensor/clocked_sensor_fmu.py).
In the usbl system (no DVL), with it and the depth sensor clocked, the run equals the
sampled-and-held FMI 2.0 one to the bit: each ping is taken in the step that ends at it
and published at the tick one latency later, with the same draws in the same order."""
from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from subjugator.api import load_system
from subjugator.engine import CoSimulation

STOP_TIME = 12.0
#: The usbl system's USBL: a ping every 1 s, published 1 s later.
PERIOD, LATENCY = 1.0, 1.0
CLOCKED = {"usbl": "SubjugatorUSBL.fmu", "depth": "SubjugatorDepth.fmu"}


def run(replacements=None, parameters=None, stop_time: float = STOP_TIME):
    simulation = CoSimulation(load_system("usbl"), replacements=replacements, stop_time=stop_time,
                              parameters=parameters)
    return simulation, simulation.run()


def test_the_usbl_s_fmi3_form_has_a_fixed_clock_shifted_by_its_latency(fmu3_directory) -> None:
    description = read_model_description(str(fmu3_directory / "SubjugatorUSBL.fmu"), validate=True)
    assert description.coSimulation.hasEventMode
    clock = next(v for v in description.modelVariables if v.type == "Clock")
    assert (clock.name, clock.causality, clock.intervalVariability) == ("usbl_clock", "input", "fixed")
    outputs = [v for v in description.modelVariables if v.causality == "output"]
    assert {v.name for v in outputs} >= {"usbl_range", "usbl_bearing", "usbl_elevation", "usbl_time", "count_usbl"}
    assert all(v.clocks == [clock] and v.variability == "discrete" for v in outputs)


@pytest.mark.parametrize("latency, estimator", [(LATENCY, False), (0.5, False), (LATENCY, True)])
def test_the_usbl_system_with_a_clocked_usbl_runs_as_the_sampled_and_held_one(fmu_directory, fmu3_directory,
                                                                              latency: float, estimator: bool) -> None:
    """Every column equal to the bit, the estimator's fused and gated USBL counts included;
    the USBL's clock ticked every period from period + latency, and only there did its
    outputs change, each fix stamped one latency before its tick (the system file's
    latency, and one that is not a whole number of periods).  With ``estimator`` the
    adaptive EKF is its FMI 3.0 form too, which updates in event mode at its clock's
    ticks (no DVL here) and re-runs such split steps for each delayed fix."""
    parameters = {"usbl.latency": latency}
    _, held = run(parameters=parameters)
    forms = {**CLOCKED, **({"estimator": "SubjugatorAdaptiveEKF.fmu"} if estimator else {})}
    simulation, clocked = run({name: fmu3_directory / file for name, file in forms.items()}, parameters)
    assert held.ok and clocked.ok, (held.error, clocked.error)
    assert clocked.columns == held.columns
    assert np.array_equal(clocked.data, held.data)
    unit = simulation.units["usbl"]
    assert unit.ticks == int((STOP_TIME - PERIOD - latency) / PERIOD + 1e-9) + 1
    times, stamps = clocked.column("time"), clocked.column("usbl.usbl_time")
    changed = np.flatnonzero(np.diff(clocked.column("usbl.count_usbl")) != 0) + 1
    phase = (times[changed] - PERIOD - latency) / PERIOD
    assert changed.size >= 5 and np.allclose(phase, np.round(phase), atol=1e-9)
    assert np.allclose(times[changed] - stamps[changed], latency)
    assert clocked.column("estimator.fused_usbl")[-1] > 0
    if estimator:
        assert simulation.units["estimator"].ticks == round(STOP_TIME / 0.2)


def test_a_latency_off_the_communication_grid_is_refused_in_one_line(fmu3_directory) -> None:
    _, result = run({"usbl": fmu3_directory / "SubjugatorUSBL.fmu"}, parameters={"usbl.latency": 0.5},
                    stop_time=3.0)
    assert result.ok                    # ticks at 1.5 s, 2.5 s: communication points (step 0.01 s)
    _, result = run({"usbl": fmu3_directory / "SubjugatorUSBL.fmu"}, parameters={"usbl.latency": 0.505},
                    stop_time=3.0)
    text = str(result.error)
    assert not result.ok and "usbl_clock" in text and "communication points" in text and "\n" not in text


def test_the_clocked_usbl_samples_and_holds_under_a_host_without_event_mode(fmu_directory, fmu3_directory) -> None:
    """fmpy's simulate_fmu runs no event mode: the FMI 3.0 form then pings and publishes in
    its steps, as the FMI 2.0 form does, every output equal to the bit."""
    inputs = np.array([(0.0, 3.0, -2.0, 4.0)], dtype=[("time", float), ("x", float), ("y", float), ("z", float)])
    runs = [simulate_fmu(str(directory / "SubjugatorUSBL.fmu"), stop_time=4.0, step_size=0.01,
                         output_interval=0.01, input=inputs) for directory in (fmu_directory, fmu3_directory)]
    assert runs[1].dtype.names == runs[0].dtype.names
    for output in runs[0].dtype.names:
        assert np.array_equal(runs[0][output], runs[1][output]), output
    assert runs[1]["count_usbl"][-1] == 3          # pings at 1, 2, 3 s published at 2, 3, 4 s

"""The adaptive EKF's FMI 3.0 form runs the update of a step that fuses a DVL ping in
event mode, at a tick of its dvl_update_clock (fmus/estimator/dvl_update_clock_fmu.py),
which ticks with the clocked DVL's clock.  The dvl system with the DVL, the depth sensor
and the estimator all clocked equals the sampled-and-held FMI 2.0 run to the bit."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi3 import FMU3Slave

from subjugator.api import load_system
from subjugator.engine import CoSimulation

STOP_TIME = 20.0
#: The dvl system's DVL period and communication step (s): the update clock's defaults.
DVL_PERIOD, STEP = 0.2, 0.01
CLOCKED = {"dvl": "SubjugatorDVL.fmu", "depth": "SubjugatorDepth.fmu", "estimator": "SubjugatorAdaptiveEKF.fmu"}


def run(replacements=None, parameters=None, stop_time: float = STOP_TIME, algorithm: str = "gauss-seidel",
        start_time: float = 0.0):
    system = dataclasses.replace(load_system("dvl"), start_time=start_time)
    simulation = CoSimulation(system, replacements=replacements, stop_time=stop_time, parameters=parameters,
                              algorithm=algorithm)
    return simulation, simulation.run()


def clocked_forms(fmu3_directory):
    return {name: fmu3_directory / file for name, file in CLOCKED.items()}


def test_the_fmi3_estimator_has_a_fixed_dvl_update_clock(fmu3_directory) -> None:
    description = read_model_description(str(fmu3_directory / "SubjugatorAdaptiveEKF.fmu"), validate=True)
    assert description.coSimulation.hasEventMode
    clock = next(v for v in description.modelVariables if v.type == "Clock")
    assert (clock.name, clock.causality, clock.intervalVariability) == ("dvl_update_clock", "input", "fixed")
    assert not any(v.clocks for v in description.modelVariables)     # the outputs change at every step


@pytest.mark.parametrize("algorithm, lag", [("gauss-seidel", 0), ("jacobi", 1)])
def test_the_dvl_system_with_a_clocked_estimator_equals_the_sampled_and_held_one(fmu_directory, fmu3_directory,
                                                                                algorithm: str, lag: int) -> None:
    """Every column of every step equal to the bit (the clocked form calls the kernel's
    predict and update apart, the FMI 2.0 form its step, which runs both: the same
    arithmetic); the estimator's clock ticked with the DVL's (under Jacobi, whose inputs
    are a step old, ``lag`` one step later), and every DVL fusion fell on such a tick."""
    _, held = run(algorithm=algorithm)
    simulation, clocked = run(clocked_forms(fmu3_directory), algorithm=algorithm,
                              parameters={"estimator.dvl_update_shift": DVL_PERIOD + lag * STEP})
    assert held.ok and clocked.ok, (held.error, clocked.error)
    assert clocked.columns == held.columns
    assert np.array_equal(clocked.data, held.data)
    estimator, dvl = simulation.units["estimator"], simulation.units["dvl"]
    assert dvl.ticks == round(STOP_TIME / DVL_PERIOD)
    assert estimator.ticks == dvl.ticks - lag
    times = clocked.column("time")
    # a ping is fused at its tick (3 rows, besides the gyro, tilt and compass of every step)
    pings = np.flatnonzero(np.diff(clocked.column("dvl.count_dvl")) != 0) + 1
    fused = pings[clocked.column("dvl.dvl_valid")[pings] == 1] + lag
    fused = fused[fused < times.size]                 # under Jacobi the last ping's is after the stop
    assert fused.size > 50
    phase = (times[fused] - DVL_PERIOD - lag * STEP) / DVL_PERIOD
    assert np.allclose(phase, np.round(phase), atol=1e-9)
    assert np.all(clocked.column("estimator.nis_dim")[fused] >= 3)


def test_the_update_clock_ticks_from_the_start_time(fmu3_directory) -> None:
    """From 0.05 s, off the period grid: the estimator's clock, as the DVL's, ticks a shift
    after the start time, and the run is again the FMI 2.0 run to the bit."""
    start, stop = 0.05, 4.05
    _, held = run(start_time=start, stop_time=stop)
    simulation, clocked = run(clocked_forms(fmu3_directory), start_time=start, stop_time=stop)
    assert held.ok and clocked.ok, (held.error, clocked.error)
    assert np.array_equal(clocked.data, held.data)
    assert simulation.units["estimator"].ticks == simulation.units["dvl"].ticks == round((stop - start) / DVL_PERIOD)


def test_an_update_clock_off_the_dvl_s_ticks_is_refused_in_one_line(fmu3_directory) -> None:
    """Shifted by one communication step (as for the Jacobi algorithm), the clock would fuse a
    ping one step late: the first ping arrives for a step that ends at no tick, and the
    estimator refuses it."""
    _, result = run(clocked_forms(fmu3_directory), parameters={"estimator.dvl_update_shift": DVL_PERIOD + STEP},
                    stop_time=1.0)
    text = str(result.error)
    assert not result.ok and "\n" not in text
    assert "dvl_update_clock" in text and "dvl_update_shift" in text and "t = 0.2 s" in text


def event_mode_estimator(fmu3_directory, tmp_path, messages: list[str]) -> tuple[FMU3Slave, dict[str, int]]:
    """The FMI 3.0 adaptive EKF (DVL preset) under fmpy's low-level API with event mode, in
    step mode at t = 0, its DVL counter 0 and the DVL valid; ``messages`` gets its log."""
    path = fmu3_directory / "SubjugatorAdaptiveEKF.fmu"
    description = read_model_description(str(path))
    references = {v.name: v.valueReference for v in description.modelVariables}
    slave = FMU3Slave(guid=description.guid, unzipDirectory=extract(str(path), str(tmp_path)),
                      modelIdentifier=description.coSimulation.modelIdentifier, instanceName="estimator")
    slave.instantiate(eventModeUsed=True, loggingOn=True,
                      logMessage=lambda env, status, category, text: messages.append(text.decode()))
    slave.enterInitializationMode(startTime=0.0, stopTime=1.0)
    slave.setInt32([references["preset"]], [1])
    slave.setInt32([references["count_dvl"], references["dvl_valid"]], [0, 1])
    slave.exitInitializationMode()
    slave.updateDiscreteStates()
    slave.enterStepMode()
    return slave, references


def test_the_update_runs_in_event_mode_at_the_tick(fmu3_directory, tmp_path) -> None:
    """The step that ends at the tick (0.2 s) with a new DVL ping only predicts (nis_dim
    still the previous step's 8 rows); in event mode at the tick the update fuses the 8
    rows and the DVL's 3."""
    slave, references = event_mode_estimator(fmu3_directory, tmp_path, [])
    nis_dim = references["nis_dim"]
    t, h = 0.0, 0.01
    for k in range(20):
        if k == 19:                                   # the ping published at 0.2 s
            slave.setInt32([references["count_dvl"]], [1])
        event, terminate, early, _ = slave.doStep(t, h)
        assert not (event or terminate or early)
        t += h
        if k < 19:
            assert slave.getInt32([nis_dim]) == [8]
    predicted = slave.getFloat64([references["P_u"]])[0]
    assert slave.getInt32([nis_dim]) == [8]           # the update has not run
    slave.enterEventMode()
    slave.setClock([references["dvl_update_clock"]], [True])
    slave.updateDiscreteStates()
    assert slave.getInt32([nis_dim]) == [11]          # gyro, tilt, compass, depth, heave and the DVL
    assert slave.getFloat64([references["P_u"]])[0] < 0.5 * predicted     # the DVL measures u
    slave.enterStepMode()
    slave.terminate()
    slave.freeInstance()


def test_a_tick_the_host_leaves_out_is_refused_at_the_next_step(fmu3_directory, tmp_path) -> None:
    """A host in event mode that does not tick the clock at 0.2 s: the step after it is
    refused (discard), with one line naming the clock and the instant."""
    messages: list[str] = []
    slave, _ = event_mode_estimator(fmu3_directory, tmp_path, messages)
    t, h = 0.0, 0.01
    for _ in range(20):
        slave.doStep(t, h)
        t += h
    with pytest.raises(Exception, match="discard"):
        slave.doStep(t, h)
    refusal = [m for m in messages if "dvl_update_clock did not tick" in m]
    assert refusal and "t = 0.2 s" in refusal[0] and "\n" not in refusal[0]
    slave.terminate()
    slave.freeInstance()

"""The Modelica Reference-FMUs (tests/reference_fmus/) under our master, against fmpy's own
simulate_fmu: every co-simulation Reference-FMU that fmpy runs, each as a one-component SSP
system, and chains of them through Feedthrough, whose outputs equal its inputs, so that a
connected input that reaches its FMU late shows as a difference at once.

fmpy steps from t_k to (k + 1) h in floating point, our master on an integer nanosecond grid
(subjugator.engine.schedule); the step sizes differ by an ulp here and there, so the
comparison allows a relative 1e-9 and reports how many values are bit-identical.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from subjugator.engine import CoSimulation, Fmi3Options
from subjugator.ssp import Component, Connection, Connector, SystemStructure, read_ssd, write_ssd

RELATIVE = 1e-9
ABSOLUTE = 1e-12


@dataclass(frozen=True)
class Case:
    """A Reference-FMU and the experiment both hosts run it over."""

    model: str
    stop_time: float
    step_size: float
    versions: tuple[int, ...] = (2, 3)
    absolute: float = ABSOLUTE
    #: It declares hasEventMode but its C code is built without event handling (Roberts at
    #: v0.0.41): it refuses eventModeUsed in fmi3InstantiateCoSimulation, under any host.
    refuses_event_mode: bool = False


#: Every Reference-FMU with a co-simulation interface.  Clocks has none (scheduled execution
#: only).  Stair asks to terminate at 9 s (fmi2Discard with fmi2Terminated; FMI 3.0's
#: terminateSimulation), which fmpy honours as the end and our master takes for a failure,
#: so it runs to 8.8 s.  Roberts' default stop time is 1e8 s at a 1e-3 s internal step; where
#: its communication points differ from fmpy's by an ulp (0.57 here, 0.5700000000000001 there),
#: the Reference-FMU's isClose decides differently whether one more internal step fits, and
#: the values differ by one internal step's change (3.2e-8 in y1 and y3) at those points only.
CASES = (
    Case("BouncingBall", 3.0, 0.01),
    Case("Dahlquist", 10.0, 0.1),
    Case("Feedthrough", 2.0, 0.01),
    Case("Resource", 1.0, 0.1),
    Case("Stair", 8.8, 0.2),
    Case("VanDerPol", 20.0, 0.01),
    Case("Roberts", 1.0, 0.01, (3,), 1e-7, refuses_event_mode=True),
)


def write_system(path: Path, components: list[Component], connections: list[Connection],
                 stop_time: float, step_size: float) -> SystemStructure:
    """Write the system as an .ssd and read it back: the master runs what the file says."""
    write_ssd(SystemStructure(path.stem, components, connections, 0.0, stop_time, step_size), path)
    return read_ssd(path)


def master_run(system: SystemStructure, fmi3: Fmi3Options = Fmi3Options()):
    result = CoSimulation(system, fmi3=fmi3).run()
    assert result.ok, result.error
    return result


def fmpy_run(fmu: Path, case: Case, **options) -> np.ndarray:
    return simulate_fmu(str(fmu), fmi_type="CoSimulation", start_time=0.0, stop_time=case.stop_time,
                        output_interval=case.step_size, **options)


def at_communication_points(theirs: np.ndarray, times: np.ndarray) -> np.ndarray:
    """fmpy's rows at the communication points: after an early return or an event it records
    at the event's time too, and twice at an event (before and after event mode); the
    last row at each point is the one the master goes on from."""
    rows = [np.flatnonzero(np.isclose(theirs["time"], t, rtol=1e-12, atol=1e-12))[-1] for t in times]
    return theirs[rows]


def recorded_outputs(fmu: Path) -> list[str]:
    """The outputs our master records: Real and Integer ones (FMI 3.0: floats and integers)."""
    kinds = ("Real", "Integer", "Enumeration", "Float64", "Float32", "Int8", "UInt8", "Int16", "UInt16",
             "Int32", "UInt32", "Int64", "UInt64")
    return [v.name for v in read_model_description(str(fmu)).modelVariables
            if v.causality == "output" and v.type in kinds and not v.dimensions]


def assert_same(ours: np.ndarray, theirs: np.ndarray, what: str, absolute: float = ABSOLUTE) -> int:
    """Equal within RELATIVE or ``absolute``; the number of bit-identical values."""
    assert ours.shape == theirs.shape, f"{what}: {ours.shape} rows here, {theirs.shape} in fmpy"
    np.testing.assert_allclose(ours, theirs.astype(float), rtol=RELATIVE, atol=absolute, err_msg=what)
    return int(np.sum(ours == theirs))


def single(fmu: Path, case: Case, tmp_path: Path) -> SystemStructure:
    return write_system(tmp_path / f"{case.model}.ssd", [Component(case.model, str(fmu))], [],
                        case.stop_time, case.step_size)


@pytest.mark.parametrize("case", [c for c in CASES if 2 in c.versions], ids=lambda c: c.model)
def test_each_fmi2_reference_fmu_runs_as_fmpy_runs_it(reference_fmus, case: Case, tmp_path) -> None:
    fmu = reference_fmus[2] / f"{case.model}.fmu"
    ours = master_run(single(fmu, case, tmp_path))
    theirs = fmpy_run(fmu, case)
    outputs = recorded_outputs(fmu)
    assert outputs, f"{case.model} has no output to compare"
    assert_same(ours.column("time"), theirs["time"], "time")
    for name in outputs:
        assert_same(ours.column(f"{case.model}.{name}"), theirs[name], f"{case.model}.{name}", case.absolute)


def test_a_feedthrough_chain_passes_every_value_on_from_initialization(reference_fmus, tmp_path) -> None:
    """Stair's counter and VanDerPol's x0 through two Feedthroughs in a row: each Feedthrough's
    output at every communication point, t = 0 included, is the value at its input, which is
    the output of the FMU before it.  At t = 0 that holds only if the master sets connected
    inputs before it leaves initialization mode (FMI 2.0, 4.2.4: the outputs of
    fmi2ExitInitializationMode depend on the inputs set in initialization mode)."""
    fmus = reference_fmus[2]
    case = Case("chain", 8.8, 0.2)
    components = [
        Component("stair", str(fmus / "Stair.fmu"), [Connector("counter", "output", "Integer")]),
        Component("vdp", str(fmus / "VanDerPol.fmu"), [Connector("x0", "output", "Real")]),
        Component("first", str(fmus / "Feedthrough.fmu"),
                  [Connector("Int32_input", "input", "Integer"), Connector("Float64_continuous_input", "input", "Real"),
                   Connector("Int32_output", "output", "Integer"),
                   Connector("Float64_continuous_output", "output", "Real")]),
        Component("second", str(fmus / "Feedthrough.fmu"),
                  [Connector("Int32_input", "input", "Integer"), Connector("Float64_continuous_input", "input", "Real")]),
    ]
    connections = [Connection("stair", "counter", "first", "Int32_input"),
                   Connection("vdp", "x0", "first", "Float64_continuous_input"),
                   Connection("first", "Int32_output", "second", "Int32_input"),
                   Connection("first", "Float64_continuous_output", "second", "Float64_continuous_input")]
    ours = master_run(write_system(tmp_path / "chain.ssd", components, connections, case.stop_time,
                                   case.step_size))
    stair = fmpy_run(fmus / "Stair.fmu", case)
    vdp = fmpy_run(fmus / "VanDerPol.fmu", case)
    assert_same(ours.column("stair.counter"), stair["counter"], "stair.counter")
    assert_same(ours.column("vdp.x0"), vdp["x0"], "vdp.x0")
    for name in ("first", "second"):
        assert_same(ours.column(f"{name}.Int32_output"), stair["counter"], f"{name}.Int32_output")
        assert_same(ours.column(f"{name}.Float64_continuous_output"), vdp["x0"], f"{name}.Float64_continuous_output")


@pytest.mark.parametrize("modes", ["as_asked", "plain"])
@pytest.mark.parametrize("case", [c for c in CASES if 3 in c.versions], ids=lambda c: c.model)
def test_each_fmi3_reference_fmu_runs_as_fmpy_runs_it(reference_fmus, case: Case, modes: str, tmp_path) -> None:
    """As the FMU asks (event mode if it has one, early return if it might return early),
    against fmpy with the same choices; and plainly (neither), against fmpy's defaults."""
    fmu = reference_fmus[3] / f"{case.model}.fmu"
    cs = read_model_description(str(fmu)).coSimulation
    if modes == "as_asked":
        event_mode = cs.hasEventMode
        early_return = cs.mightReturnEarlyFromDoStep or cs.canReturnEarlyAfterIntermediateUpdate
    else:
        event_mode = early_return = False
    if event_mode and case.refuses_event_mode:
        result = CoSimulation(single(fmu, case, tmp_path), fmi3=Fmi3Options(event_mode, early_return)).run()
        assert str(result.error) == (f"{case.model}: fmi3InstantiateCoSimulation returned error: "
                                     f"Event Mode is not supported.")
        with pytest.raises(Exception, match="Failed to instantiate FMU"):
            fmpy_run(fmu, case, use_event_mode=True, early_return_allowed=early_return)
        return
    ours = master_run(single(fmu, case, tmp_path), Fmi3Options(event_mode, early_return))
    theirs = at_communication_points(fmpy_run(fmu, case, use_event_mode=event_mode,
                                              early_return_allowed=early_return), ours.column("time"))
    outputs = recorded_outputs(fmu)
    assert outputs, f"{case.model} has no output to compare"
    for name in outputs:
        assert_same(ours.column(f"{case.model}.{name}"), theirs[name], f"{case.model}.{name}", case.absolute)


def test_the_fmi3_bouncing_ball_returns_early_and_bounces_in_event_mode(reference_fmus, tmp_path) -> None:
    """Event mode and early return do run: BouncingBall returns early at each bounce, the
    master enters event mode there and finishes the communication step after it."""
    fmu = reference_fmus[3] / "BouncingBall.fmu"
    case = next(c for c in CASES if c.model == "BouncingBall")
    simulation = CoSimulation(single(fmu, case, tmp_path), fmi3=Fmi3Options(event_mode=True, early_return=True))
    result = simulation.run()
    assert result.ok, result.error
    ball = simulation.units["BouncingBall"]
    # in 3 s from 1 m: 23 early returns, each into event mode, the event mode after
    # initialization, and one event met at a communication point (25 here)
    assert ball.early_returns >= 10 and ball.events > ball.early_returns, (ball.early_returns, ball.events)
    heights = result.column("BouncingBall.h")
    assert heights.min() >= -1e-3 and heights[0] == 1.0


def test_a_mixed_fmi2_fmi3_system_runs_as_its_parts_do(reference_fmus, tmp_path) -> None:
    """FMI 2.0 Stair and FMI 3.0 VanDerPol feed an FMI 3.0 Feedthrough, which feeds an FMI 2.0
    one, in one SSP system: every value reaches the end of the chain (from t = h on: the
    value at t = 0 is the feedthrough chain test's)."""
    case = Case("mixed", 8.8, 0.2)
    fmi2, fmi3 = reference_fmus[2], reference_fmus[3]
    components = [
        Component("stair", str(fmi2 / "Stair.fmu"), [Connector("counter", "output", "Integer")]),
        Component("vdp", str(fmi3 / "VanDerPol.fmu"), [Connector("x0", "output", "Real")]),
        Component("first", str(fmi3 / "Feedthrough.fmu"),
                  [Connector("Int32_input", "input", "Integer"), Connector("Float64_continuous_input", "input", "Real"),
                   Connector("Int32_output", "output", "Integer"),
                   Connector("Float64_continuous_output", "output", "Real")]),
        Component("second", str(fmi2 / "Feedthrough.fmu"),
                  [Connector("Int32_input", "input", "Integer"), Connector("Float64_continuous_input", "input", "Real")]),
    ]
    connections = [Connection("stair", "counter", "first", "Int32_input"),
                   Connection("vdp", "x0", "first", "Float64_continuous_input"),
                   Connection("first", "Int32_output", "second", "Int32_input"),
                   Connection("first", "Float64_continuous_output", "second", "Float64_continuous_input")]
    ours = master_run(write_system(tmp_path / "mixed.ssd", components, connections, case.stop_time,
                                   case.step_size))
    stair = fmpy_run(fmi2 / "Stair.fmu", case)
    vdp = fmpy_run(fmi3 / "VanDerPol.fmu", case)
    assert_same(ours.column("stair.counter"), stair["counter"], "stair.counter")
    assert_same(ours.column("vdp.x0"), vdp["x0"], "vdp.x0")
    for name in ("first", "second"):
        assert_same(ours.column(f"{name}.Int32_output")[1:], stair["counter"][1:], f"{name}.Int32_output")
        assert_same(ours.column(f"{name}.Float64_continuous_output")[1:], vdp["x0"][1:],
                    f"{name}.Float64_continuous_output")


@pytest.fixture(scope="module")
def clocked_sampler(tmp_path_factory) -> Path:
    from reference_fmu_build import build_clocked_sampler
    return build_clocked_sampler(tmp_path_factory.mktemp("clocked_sampler"))


def sampled_system(reference_fmus, sampler: Path, tmp_path: Path, step_size: float) -> SystemStructure:
    components = [Component("vdp", str(reference_fmus[3] / "VanDerPol.fmu"), [Connector("x0", "output", "Real")]),
                  Component("sensor", str(sampler), [Connector("u", "input", "Real")])]
    return write_system(tmp_path / "sampled.ssd", components, [Connection("vdp", "x0", "sensor", "u")],
                        3.0, step_size)


def test_the_master_ticks_a_periodic_clock(reference_fmus, clocked_sampler, tmp_path) -> None:
    """The sensor's clock ticks every 0.5 s, on every fifth communication point: in event mode
    there it takes VanDerPol's x0 and counts; between ticks it holds.  fmpy's simulate_fmu
    ticks no clock: its run of the same FMU never samples."""
    simulation = CoSimulation(sampled_system(reference_fmus, clocked_sampler, tmp_path, 0.1))
    result = simulation.run()
    assert result.ok, result.error
    times, x0 = result.column("time"), result.column("vdp.x0")
    ticks = np.floor(times / 0.5 + 1e-9).astype(int)              # the latest tick's number
    assert np.array_equal(result.column("sensor.samples"), ticks + 1)
    latest_tick = np.array([np.flatnonzero(np.isclose(times, 0.5 * k))[0] for k in ticks])
    # from the tick at 0.5 s on; the tick at t = 0 samples the input as initialization left it
    after = times >= 0.5 - 1e-9
    assert np.array_equal(result.column("sensor.y")[after], x0[latest_tick][after])
    assert simulation.units["sensor"].ticks == 7 and simulation.units["sensor"].events == 7
    unticked = simulate_fmu(str(clocked_sampler), start_values={"u": 2.0})
    assert np.all(unticked["samples"] == 0) and np.all(unticked["y"] == 0.0)


def test_a_clock_between_communication_points_is_refused_in_one_line(reference_fmus, clocked_sampler,
                                                                     tmp_path) -> None:
    result = CoSimulation(sampled_system(reference_fmus, clocked_sampler, tmp_path, 0.2)).run()
    assert str(result.error) == ("component 'sensor': input clock sample ticks at 0.5 s, inside the "
                                 "communication step from 0.4 s to 0.6 s: its interval 0.5 s and shift 0 s "
                                 "from the start time 0 s must fall on communication points")
    assert result.reached_time == pytest.approx(0.4)

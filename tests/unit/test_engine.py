"""The stepping loop with toy units: what the algorithms, observers and manipulators
promise, independent of any FMU."""
from __future__ import annotations

import math

import numpy as np
import pytest

from subjugator.engine import (ALGORITHMS, DEFAULT_ALGORITHM, Binding, DivergenceCheck, Execution, GaussSeidel,
                                  Jacobi, Observer, ParameterOverrides, Progress, Recorder, ScheduledValues,
                                  VariableInfo, algorithm_named)
from subjugator.engine.schedule import communication_points, stepping_order
from subjugator.errors import BoundError, CoSimulationError, DivergenceError, ExperimentError
from subjugator.ssp import Connection


class Toy:
    """y = gain * u + offset after each step, u its one input (0 when unconnected)."""

    def __init__(self, name: str, gain: float = 1.0, offset_per_step: float = 0.0) -> None:
        self.name = name
        self.values = {"u": 0.0, "y": 0.0, "gain": gain, "offset": 0.0}
        self.offset_per_step = offset_per_step
        self.variables = {"u": VariableInfo("u", "input", "Real", has_start=True),
                          "y": VariableInfo("y", "output", "Real"),
                          "gain": VariableInfo("gain", "parameter", "Real", has_start=True)}
        self.output_names = ["y"]
        self.messages: list = []
        self.calls: list[str] = []
        self.fail_at: float | None = None

    def instantiate(self) -> None:
        self.calls.append("instantiate")

    def set_value(self, name: str, value: object) -> None:
        self.calls.append(f"set {name}")
        self.values[name] = float(value)

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        self.calls.append("enter")

    def exit_initialization(self) -> None:
        self.calls.append(f"exit u={self.values['u']:g}")

    def connect(self, latest, outputs, inputs) -> None:
        self.latest, self.outputs, self.inputs = latest, outputs, list(inputs)

    def read_outputs(self) -> None:
        self.latest[self.outputs.start] = self.values["y"]

    def write_inputs(self) -> None:
        for name, source in self.inputs:
            self.values[name] = float(self.latest[source])

    def step(self, t: float, h: float) -> None:
        if self.fail_at is not None and t >= self.fail_at:
            raise CoSimulationError(self.name, "fmi2DoStep", t, "discard", ["toy refuses"])
        self.values["offset"] += self.offset_per_step
        self.values["y"] = self.values["gain"] * self.values["u"] + self.values["offset"]

    def release(self) -> bool:
        self.calls.append("release")
        return True


def _chain(algorithm, steps: int = 3, **options):
    """clock (y = 1, 2, 3, ...) -> double (y = 2 u)."""
    clock_unit, double = Toy("clock", gain=0.0, offset_per_step=1.0), Toy("double", gain=2.0)
    units = {"clock": clock_unit, "double": double}
    connections = [Connection("clock", "y", "double", "u")]
    recorder = Recorder()
    execution = Execution(units, connections, stepping_order(list(units), connections), start_time=0.0,
                          stop_time=steps * 0.1, step_size=0.1, algorithm=algorithm,
                          observers=[*options.pop("observers", []), recorder], **options)
    return execution, recorder, units


def test_gauss_seidel_sees_this_steps_outputs_jacobi_the_previous_ones() -> None:
    for algorithm, expected in (("gauss-seidel", [0, 2, 4, 6]), ("jacobi", [0, 0, 2, 4])):
        execution, recorder, _ = _chain(algorithm)
        report = execution.run()
        assert report.error is None and report.steps == 3
        data = recorder.recorded()
        assert execution.columns == ["time", "clock.y", "double.y"]
        assert data[:, 1].tolist() == [0, 1, 2, 3]
        assert data[:, 2].tolist() == expected, algorithm
        assert data[:, 0].tolist() == communication_points(0.0, 0.1, 3)


def test_the_algorithms_by_name_and_the_one_default() -> None:
    assert {name: type(a) for name, a in ALGORITHMS.items()} == {"gauss-seidel": GaussSeidel, "jacobi": Jacobi}
    assert DEFAULT_ALGORITHM is ALGORITHMS["gauss-seidel"] and algorithm_named(None) is DEFAULT_ALGORITHM
    assert _chain("gauss-seidel")[0].algorithm is DEFAULT_ALGORITHM
    execution = Execution({}, [], [], start_time=0.0, stop_time=0.1, step_size=0.1)
    assert execution.algorithm is DEFAULT_ALGORITHM
    with pytest.raises(ExperimentError, match="algorithm 'runge-kutta' is not one of gauss-seidel, jacobi"):
        _chain("runge-kutta")


class Backwards:
    """Gauss-Seidel against the stepping order: an Algorithm that is neither registered nor built in."""

    name = "backwards"

    def bind(self, units):
        return GaussSeidel().bind(list(reversed(units)))


def test_an_algorithm_object_is_used_as_it_is() -> None:
    """double steps before clock, so it sees the previous step's clock output, as under Jacobi."""
    backwards = Backwards()
    execution, recorder, _ = _chain(backwards)
    assert algorithm_named(backwards) is backwards and execution.algorithm is backwards
    assert execution.run().error is None
    assert recorder.recorded()[:, 2].tolist() == [0, 0, 2, 4]


def test_parameters_and_connected_inputs_are_set_inside_initialisation() -> None:
    """As an FMI 2.0 host does: enter, set the parameters, set the connected inputs from
    the outputs' initial values, then exit (the clock's initial output is 7 here)."""
    execution, recorder, units = _chain("gauss-seidel", manipulators=[
        ParameterOverrides([Binding("double", "gain", 3.0)])])
    units["clock"].values["y"] = 7.0
    execution.run()
    assert units["double"].calls == ["instantiate", "enter", "set gain", "exit u=7", "release"]
    assert recorder.recorded()[-1, 2] == 9.0


class Feedthrough(Toy):
    """A Toy whose output follows its input inside initialisation too: y = gain u + bias."""

    def __init__(self, name: str, gain: float, bias: float = 0.0) -> None:
        super().__init__(name, gain)
        self.bias, self.initialising = bias, False

    def enter_initialization(self, start_time: float, stop_time: float) -> None:
        super().enter_initialization(start_time, stop_time)
        self.initialising = True

    def exit_initialization(self) -> None:
        super().exit_initialization()
        self.initialising = False

    def read_outputs(self) -> None:
        if self.initialising:
            self.values["y"] = self.values["gain"] * self.values["u"] + self.bias
        super().read_outputs()


def test_initial_values_settle_along_a_feedthrough_chain_against_the_order() -> None:
    """source -> middle -> last, stepped last first: each pass moves the initial value one
    unit on, and every input holds its settled value when the units leave initialisation."""
    units = {"source": Feedthrough("source", 0.0, bias=5.0), "middle": Feedthrough("middle", 2.0),
             "last": Feedthrough("last", 3.0)}
    connections = [Connection("source", "y", "middle", "u"), Connection("middle", "y", "last", "u")]
    execution = Execution(units, connections, ["last", "middle", "source"], start_time=0.0, stop_time=0.1,
                          step_size=0.1)
    assert execution.run().error is None
    assert units["middle"].calls[2] == "exit u=5" and units["last"].calls[2] == "exit u=10"


def test_scheduled_values_apply_before_the_step_that_starts_at_their_time() -> None:
    execution, recorder, _ = _chain("gauss-seidel", steps=4, manipulators=[
        ScheduledValues([(0.2, Binding("double", "gain", 10.0))])])
    execution.run()
    assert recorder.recorded()[:, 2].tolist() == [0, 2, 4, 30, 40]


def test_observers_see_every_step_in_order() -> None:
    seen: list[tuple] = []

    class Watch(Observer):
        def started(self, execution):
            seen.append(("started", execution.steps))

        def step_starting(self, k, t):
            seen.append(("starting", k, round(t, 9)))

        def step_complete(self, k, t):
            seen.append(("complete", k, round(t, 9)))

        def finished(self, execution, error):
            seen.append(("finished", error))

    execution, _, _ = _chain("gauss-seidel", steps=2, observers=[Watch()])
    execution.run()
    assert seen == [("started", 2), ("starting", 0, 0.0), ("complete", 1, 0.1), ("starting", 1, 0.1),
                    ("complete", 2, 0.2), ("finished", None)]


def test_progress_reports_the_start_every_n_steps_and_the_end() -> None:
    reports: list[tuple[int, int]] = []
    execution, _, _ = _chain("gauss-seidel", steps=5, observers=[Progress(lambda d, n: reports.append((d, n)),
                                                                          every=2)])
    execution.run()
    assert reports == [(0, 5), (2, 5), (4, 5), (5, 5)]


def test_a_failing_unit_ends_the_run_keeping_the_rows_and_releasing_every_unit() -> None:
    execution, recorder, units = _chain("gauss-seidel", steps=5)
    units["double"].fail_at = 0.2
    report = execution.run()
    assert isinstance(report.error, CoSimulationError) and "toy refuses" in str(report.error)
    assert report.steps == 2 and len(recorder.recorded()) == 3
    assert report.released == ["clock", "double"]


def test_divergence_ends_the_run_before_the_row_is_kept() -> None:
    execution, recorder, _ = _chain("gauss-seidel", steps=5, observers=[DivergenceCheck({"double.y": 5.0})])
    report = execution.run()
    assert isinstance(report.error, DivergenceError)
    assert str(report.error) == "double.y = 6 exceeds its bound 5 at t = 0.3 s"
    assert recorder.recorded()[:, 2].tolist() == [0, 2, 4]


@pytest.mark.filterwarnings("ignore:invalid value encountered in dot")   # inf * 0, meant
def test_a_non_finite_output_is_named() -> None:
    execution, recorder, units = _chain("gauss-seidel", steps=3, observers=[DivergenceCheck()])
    units["clock"].offset_per_step = math.inf
    report = execution.run()
    assert str(report.error) == "clock.y became inf at t = 0.1 s"
    assert len(recorder.recorded()) == 1


@pytest.mark.parametrize("limit", [0.0, -1.0, math.nan, math.inf, "5"])
def test_a_bound_must_be_a_positive_number(limit) -> None:
    with pytest.raises(BoundError, match="must be a positive number"):
        DivergenceCheck({"plant.x": limit})


def test_stepping_order_cuts_a_loop_at_the_back_edge() -> None:
    """Figure 3: guidance has no input; the loop controller -> plant -> estimator -> controller."""
    links = [Connection("guidance", "x_d", "controller", "x_d"), Connection("estimator", "x", "controller", "x"),
             Connection("controller", "f", "plant", "f"), Connection("plant", "z", "estimator", "z"),
             Connection("controller", "f", "estimator", "f")]
    names = ["estimator", "plant", "controller", "guidance"]
    assert stepping_order(names, links) == ["guidance", "controller", "plant", "estimator"]


def test_the_time_grid_ends_exactly_where_the_next_step_begins() -> None:
    times = communication_points(0.0, 0.01, 30000)
    assert times[-1] == 300.0 and np.all(np.diff(times) > 0)
    assert all(abs(b - a - 0.01) < 1e-12 for a, b in zip(times[:-1], times[1:]))

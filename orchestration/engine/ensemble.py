"""N runs of one system stepped together in this interpreter: an ensemble.

A Monte Carlo study or a sweep runs one system many times with other parameters
(seeds, scales).  Run one after the other, every run pays the models' Python glue at
every step; stepped together, a model with a batched kernel (fmus/common/ensemble_models.py)
advances all runs in one call, and a component that is the same in every run (the
guidance) steps once for all.  Each run is the in-process run it would be alone
(:class:`.inprocess.InProcessSimulation`: the same model classes, bindings, initialisation,
observers and stepping order), so its result is that run's, to the bit: only the loop
is shared (orchestration/engine/ensemble_steppers.py says how each component steps).

A run that fails (a diverged state, a refused input) ends there with the error the
in-process run would have had; the others step on.  The runs share one row each of one
(N, columns) array of latest outputs, so that the inputs of a batched model are gathered
for every run with one indexing.
"""
from __future__ import annotations

import time as clock
from pathlib import Path
from typing import Callable, Mapping, Sequence

import numpy as np

from subjugator.errors import RUN_FAILURES, ConfigurationError, NotBatchable

from .algorithms import DEFAULT_ALGORITHM, Algorithm, algorithm_named
from .ensemble_observers import BatchedRecording, observed
from .ensemble_steppers import BatchedStepper, PerRunStepper, SharedStepper, shareable
from .execution import Execution
from .inprocess import InProcessSimulation
from .result import RunResult
from .schedule import output_layout

#: The adapter of a model identifier's slaves for a whole ensemble, or None.
AdapterOf = Callable[[str], "Callable[[list], object] | None"]


class EnsembleSimulation:
    """The runs ``parameters`` (one mapping per run, as Simulation's) of ``system``.

    ``model_classes`` and ``classes`` (a component's replacement) as InProcessSimulation's;
    ``adapters`` gives, for a model identifier,
    what steps its slaves of all runs at once, called with those slaves (it raises
    subjugator.errors.NotBatchable when they cannot be: they then step run by run).
    ``stepping`` says, after run(), how each component was stepped and, if not batched, why.
    """

    def __init__(self, system, parameters: Sequence[Mapping[str, object]], *,
                 model_classes: Callable[[str], type], classes: Mapping[str, type] | None = None,
                 adapters: AdapterOf = lambda identifier: None,
                 algorithm: str | Algorithm = DEFAULT_ALGORITHM, step_size: float | None = None,
                 stop_time: float | None = None, bounds: Mapping[str, float] | None = None) -> None:
        self.system = system
        self.algorithm = algorithm_named(algorithm)
        self.adapters = adapters
        self.classes = dict(classes or {})
        self.simulations = [InProcessSimulation(system, model_classes=model_classes, classes=self.classes,
                                                parameters=p,
                                                algorithm=self.algorithm, step_size=step_size,
                                                stop_time=stop_time, bounds=bounds) for p in parameters]
        self.stepping: dict[str, str] = {}

    def run(self) -> list[RunResult]:
        """Every run to its stop time (or its failure), in the order of ``parameters``."""
        results: list[RunResult | None] = [None] * len(self.simulations)
        prepared: list[tuple[int, Execution]] = []
        for n, simulation in enumerate(self.simulations):
            try:
                prepared.append((n, simulation.prepare()))
            except ConfigurationError as error:
                results[n] = simulation.refused(error)
        if prepared:
            self._run_together(prepared, results)
        return results

    def _run_together(self, prepared: list[tuple[int, Execution]], results: list) -> None:
        first = prepared[0][1]
        columns, slices = output_layout(first.order, {n: u.output_names for n, u in first.units.items()})
        latest = np.zeros((len(prepared), len(columns) - 1))
        errors: dict[int, BaseException] = {}
        started: list[int] = []
        for row, (_, execution) in enumerate(prepared):
            execution.latest_storage = latest[row]
            try:
                execution.start()
                started.append(row)
            except RUN_FAILURES as error:
                errors[row] = error
        clock_start = clock.perf_counter()
        if started:
            executions = [prepared[row][1] for row in range(len(prepared))]
            steppers = self._steppers(executions, started, latest, slices)
            self._loop(executions, steppers, np.array(started, dtype=np.intp), errors, latest)
        share = (clock.perf_counter() - clock_start) / max(1, len(started))
        for row, (n, execution) in enumerate(prepared):
            report = execution.finish(errors.get(row))
            simulation = self.simulations[n]
            recorder = simulation.recorder
            results[n] = RunResult(report.columns, recorder.recorded(), report.order, share,
                                   max(recorder.rows - 1, 0), report.error, report.messages, report.released,
                                   simulation.notices, simulation.stop_time)

    def _steppers(self, executions: list[Execution], started: list[int], latest: np.ndarray,
                  slices: dict[str, slice]) -> list:
        """One stepper per component, in stepping order, over the runs that started (a run
        that did not start keeps the first started run's units in its place, never stepped)."""
        steppers = []
        for name in executions[0].order:
            units = [executions[r].units[name] for r in range(len(executions))]
            live = [units[r] for r in started]
            units = [u if r in started else live[0] for r, u in enumerate(units)]
            stepper, how = self._stepper(name, self._identifier(name), units, started[0], latest, slices[name])
            self.stepping[name] = how
            steppers.append(stepper)
        return steppers

    def _identifier(self, name: str) -> str:
        """The model identifier of component ``name``: its replacement's class name if replaced."""
        if name in self.classes:
            return self.classes[name].__name__
        return next(Path(c.source).stem for c in self.system.components if c.name == name)

    def _stepper(self, name: str, identifier: str, units: list, leader: int, latest: np.ndarray,
                 outputs: slice):
        live = list({id(u): u for u in units}.values())
        adapter = self.adapters(identifier) if not any(u.connected_integer_inputs for u in live) else None
        if adapter is not None and all(type(u.slave).__name__ == type(live[0].slave).__name__ for u in live):
            try:
                model = adapter([u.slave for u in units])
                return BatchedStepper(name, model, units, latest, outputs), "batched"
            except NotBatchable as reason:
                why = str(reason)
        else:
            why = "no batched kernel"
        if len(live) > 1 and shareable(live):
            return SharedStepper(units, leader, latest, outputs), "shared (the same in every run)"
        return PerRunStepper(units), f"run by run ({why})"

    def _loop(self, executions: list[Execution], steppers: list, rows: np.ndarray,
              errors: dict[int, BaseException], latest: np.ndarray) -> None:
        """The communication steps of all runs: per component one stepper call for all runs
        still going; the standard observers batched (.ensemble_observers), any other
        run's hooks called run by run as Execution._loop calls them."""
        first = executions[0]
        times, steps = first.times, first.steps
        standard = [int(r) for r in rows if observed(executions[r]) is not None]
        recording = BatchedRecording(executions, standard, latest)
        hooks = {int(r): executions[r].step_hooks() for r in rows if int(r) not in recording.checks}
        jacobi = self.algorithm.name == "jacobi"
        for k in range(steps):
            t, h = times[k], times[k + 1] - times[k]
            for r, (before, _) in hooks.items():
                if before and r in rows:
                    for hook in before:
                        hook(k, t)
            failed: dict[int, BaseException] = {}
            if jacobi:
                for stepper in steppers:
                    stepper.write(rows)
                for stepper in steppers:
                    failed.update(stepper.step(rows, t, h))
                for stepper in steppers:
                    stepper.read(rows)
            else:
                for stepper in steppers:
                    stepper.write(rows)
                    now = stepper.step(rows, t, h)
                    if now:
                        failed.update(now)
                        rows = rows[~np.isin(rows, list(now))]
                    stepper.read(rows)
            rows = self._ended(rows, failed, errors)
            for r in rows.tolist():
                executions[r].completed_steps = k + 1
            failed = recording.step_complete(rows, k + 1, times[k + 1])
            for r, (_, after) in hooks.items():
                if r in failed or not np.any(rows == r):
                    continue
                try:
                    for hook in after:
                        hook(k + 1, times[k + 1])
                except RUN_FAILURES as error:
                    failed[r] = error
            rows = self._ended(rows, failed, errors)
            if not len(rows):
                return

    @staticmethod
    def _ended(rows: np.ndarray, failed: dict[int, BaseException], errors: dict[int, BaseException]) -> np.ndarray:
        """``rows`` without those that failed, whose errors are kept (the first one of each run)."""
        for r, error in failed.items():
            errors.setdefault(r, error)
        return rows[~np.isin(rows, list(failed))] if failed else rows

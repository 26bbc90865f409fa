"""The paper's plant (every effect off) of every run of an ensemble, in one kernel call a step.

What PlantStepping._paper_step and PlantVariables._publish do for one FMU
(fmus/plant/plant_stepping_fmu.py, plant_variables_fmu.py), done for N runs on their
stacked value stores by paper_plant_kernel.paper_step_batch, which calls paper_step, the
FMU's own call, for each run: the same numbers to the bit (fmus/common/ensemble_models.py).
A plant with any effect on steps run by run.
"""
from __future__ import annotations

import numpy as np

from ..common.compiled import compiled_or_source
from ..common.ensemble_models import NotBatchable, block_positions, refused, shared, stacked, traced
from ..common.kinematics import singular_pitch
from ..common.vehicle import STATE_NAMES
from . import paper_plant_kernel as _paper_plant_kernel_source

paper_plant_kernel = compiled_or_source(_paper_plant_kernel_source)

#: How many sample counters the paper step advances (the five groups its measurements
#: belong to; the DVL's stays as it is), as PlantStepping._paper_step does.
PAPER_COUNTERS = 5


class StackedDraws:
    """The next row of every run's draw stream at once, (runs, size): each stream's block
    taken whole (DrawBlock.take_rest), so the same numbers as its FMU's next_array, step
    by step.  A run that has ended keeps its rows drawn, unused, as its FMU would not."""

    def __init__(self, streams: list) -> None:
        unique = {id(s): s for s in streams}           # a run that never started stands in another's
        self.streams = list(unique.values())
        self.positions = np.array([list(unique).index(id(s)) for s in streams], dtype=np.intp)
        self.block = np.empty((0, len(streams), streams[0].size))
        self.taken = 0

    def next(self) -> np.ndarray:
        if self.taken == len(self.block):
            self.block = np.stack([s.take_rest() for s in self.streams], axis=1)[:, self.positions]
            self.taken = 0
        self.taken += 1
        return self.block[self.taken - 1]


class PaperPlantEnsemble:
    """The plants of N runs (initialised slaves of SubjugatorPlant with every effect off)."""

    def __init__(self, slaves: list) -> None:
        if not all(getattr(s, "paper_only", False) for s in slaves):
            raise NotBatchable("a plant has an effect on (only the paper's plant is batched)")
        self.slaves = slaves
        self.states = stacked([s.state for s in slaves])
        self.counts = np.array([s.counts for s in slaves], dtype=np.int64)
        self.thrust_max = stacked([s.thrust_max for s in slaves])
        self.allocation = stacked([s.dynamics.allocation for s in slaves])
        drag, inverse_mass, added_mass, current, noise_std = zip(*(s._paper_arguments for s in slaves))
        self.model = tuple(stacked(v) for v in (drag, inverse_mass, added_mass, current, noise_std))
        measured, angles = zip(*(s._measurement_positions for s in slaves))
        self.measured = shared(measured, "the measured states")
        self.angles = shared(angles, "the wrapped measurements")
        first = slaves[0]
        self.commands = block_positions(first.motor_input)
        self.paper_output = block_positions(first.paper_output)
        self.thrust_output = block_positions(first.thrust_output)
        self.counters = block_positions(first.sample_output)[1:]        # after dvl_valid
        self.applied = slice(len(STATE_NAMES) + len(self.measured), None)
        self.noise = StackedDraws([s.noise_draws for s in slaves])
        #: (dt, substeps) of each communication step size met (the times of a fixed-step run
        #: differ in their last bits, so several), as every run's FMU computes them.
        self.factors: dict[float, tuple[float, int]] = {}

    def _factors(self, h: float) -> tuple[float, int]:
        for slave in self.slaves:
            slave._step_factors(h)
        self.factors[h] = (shared([s._dt for s in self.slaves], "the plant's integration step"),
                           int(shared([s._substeps for s in self.slaves], "the plant's substeps")))
        return self.factors[h]

    def step(self, reals: np.ndarray, integers: np.ndarray, rows: np.ndarray, t: float,
             h: float) -> dict[int, list[str]]:
        dt, substeps = self.factors.get(h) or self._factors(h)
        noise = self.noise.next()[rows]
        commands = reals[rows[:, None], self.commands]
        positions = {int(r): i for i, r in enumerate(rows)}
        drag, inverse_mass, added_mass, current, noise_std = self.model

        def call(batch: np.ndarray) -> np.ndarray:
            at = [positions[int(r)] for r in batch]
            return paper_plant_kernel.paper_step_batch(
                self.states[batch], np.ascontiguousarray(commands[at]), self.thrust_max[batch],
                self.allocation[batch], dt, substeps, drag[batch], inverse_mass[batch],
                added_mass[batch], current[batch], noise_std[batch], np.ascontiguousarray(noise[at]),
                self.measured, self.angles)

        stepped, values, errors = traced(call, rows)
        failures = {r: refused(self.slaves[r], reals[r], singular_pitch(e) if isinstance(e, ArithmeticError)
                               else e, t) for r, e in errors.items()}
        state = values[:, :len(STATE_NAMES)]
        finite = np.isfinite(state).all(axis=1)
        for i in np.flatnonzero(~finite):
            r = int(stepped[i])
            try:
                self.slaves[r]._refuse_diverged(state[i].tolist())
            except Exception as error:      # the FMU's own ModelError, naming the state
                failures[r] = refused(self.slaves[r], reals[r], error, t)
        stepped, values, state = stepped[finite], values[finite], state[finite]
        self.states[stepped] = state
        self.counts[stepped, :PAPER_COUNTERS] = self.counts[stepped, :1] + 1
        reals[stepped[:, None], self.paper_output] = values
        reals[stepped[:, None], self.thrust_output] = values[:, self.applied]
        integers[stepped[:, None], self.counters] = self.counts[stepped]
        return failures

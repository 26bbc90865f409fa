"""The ensemble (orchestration/engine/ensemble.py) against the same runs through the FMUs:
every output column of every run of a batch, and the runs the ensemble executor leaves
to run processes, with the reason it gives."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from subjugator.engine.cosimulation import CoSimulation
from subjugator.errors import CoSimulationError
from subjugator.engine.ensemble import EnsembleSimulation
from subjugator.fmus.common.ensemble_models import traced
from subjugator.paths import FMU_DIRECTORY, PAPER_SYSTEM
from subjugator.project_fmus import project_ensemble_model, project_fmus, project_model_class
from subjugator.ssp import read_ssd
from subjugator.studies.ensemble_executor import _project_key, batches, why_not_batched
from subjugator.studies.executors import Job
from subjugator.studies.grid import Experiment, RunSpec
from subjugator.studies.runner import RunTask

STOP = 20.0        # s: 2,000 steps, the approach and the first turn (every signal moves)
#: A Monte Carlo point set: the scales of the study and noise seeds, SMC and EKF in the loop.
RUNS = [{"plant.hydro_scale": scale, "plant.seed": seed} for scale in (0.5, 1.0, 4.0) for seed in (0, 7)]
POSITIONS = ("plant.x", "plant.y", "plant.z", "estimator.x", "estimator.y", "estimator.z")


def through_fmus(parameters: dict, **options):
    result = CoSimulation(read_ssd(PAPER_SYSTEM), library=project_fmus(), stop_time=STOP,
                          parameters=parameters, **options).run()
    return result


def ensemble(runs: list[dict], **options) -> tuple[EnsembleSimulation, list]:
    simulation = EnsembleSimulation(read_ssd(PAPER_SYSTEM), runs, model_classes=project_model_class,
                                    adapters=project_ensemble_model, stop_time=STOP, **options)
    return simulation, simulation.run()


def assert_same_run(batched, alone) -> None:
    """Same columns, rows and outcome; positions within 1e-9 m, and every column equal."""
    assert batched.columns == alone.columns
    assert batched.data.shape == alone.data.shape
    for name in POSITIONS if len(alone.data) else ():
        assert np.max(np.abs(batched.column(name) - alone.column(name))) <= 1e-9, name
    np.testing.assert_array_equal(batched.data, alone.data)
    assert (batched.error is None) == (alone.error is None)
    if alone.error is not None:       # the same error; a failed call is named in Python (in process)
        assert type(batched.error) is type(alone.error)
        if isinstance(alone.error, CoSimulationError):
            assert (batched.error.component, batched.error.time) == (alone.error.component, alone.error.time)
            assert batched.error.fmu_messages[-1:] == alone.error.fmu_messages[-1:]
        else:
            assert str(batched.error) == str(alone.error)


def test_a_batch_equals_its_runs_through_the_fmus() -> None:
    simulation, results = ensemble(RUNS)
    assert simulation.stepping == {"guidance": "shared (the same in every run)", "controller": "batched",
                                   "plant": "batched", "estimator": "batched"}
    moving = 0
    for parameters, batched in zip(RUNS, results):
        alone = through_fmus(parameters)
        assert alone.ok, alone.error
        assert_same_run(batched, alone)
        moving = max(moving, int((np.ptp(alone.data, axis=0) > 0).sum()))
    assert moving > 60, "the comparison must cover signals that change"
    # the runs differ from one another: a batch is not one run copied
    assert not np.array_equal(results[0].column("plant.x"), results[1].column("plant.x"))


def test_runs_that_end_early_end_as_alone_and_the_others_go_on() -> None:
    """A bound that some runs cross at their own times (the divergence check), and a run
    refused before it starts: each as through the FMUs, the rest to their stop time."""
    bounds = {"plant.x": 5.0}
    runs = RUNS[:4] + [{"plant.hydro_scale": -1.0}]
    _, results = ensemble(runs, bounds=bounds)
    ended = 0
    for parameters, batched in zip(runs, results):
        alone = through_fmus(parameters, bounds=bounds)
        assert_same_run(batched, alone)
        ended += alone.error is not None
    assert ended >= 2 and results[0].reached_time != results[-1].reached_time


def test_a_controller_without_a_batched_kernel_steps_run_by_run() -> None:
    pd = {"controller": project_model_class("SubjugatorPD")}
    simulation = EnsembleSimulation(read_ssd(PAPER_SYSTEM), RUNS[:3], model_classes=project_model_class,
                                    classes=pd, adapters=project_ensemble_model, stop_time=STOP)
    results = simulation.run()
    assert simulation.stepping["controller"].startswith("run by run")
    for parameters, batched in zip(RUNS[:3], results):
        alone = CoSimulation(read_ssd(PAPER_SYSTEM), library=project_fmus(), stop_time=STOP,
                             parameters=parameters,
                             replacements={"controller": FMU_DIRECTORY / "SubjugatorPD.fmu"}).run()
        assert_same_run(batched, alone)


def test_a_failing_run_of_a_batched_call_is_found_and_the_others_kept() -> None:
    def call(rows: np.ndarray) -> np.ndarray:
        if 2 in rows:
            raise ValueError("an input is not finite")
        return np.array([[float(r), 2.0 * r] for r in rows])

    stepped, values, failures = traced(call, np.array([0, 1, 2, 3]))
    assert stepped.tolist() == [0, 1, 3]
    assert values.tolist() == [[0.0, 0.0], [1.0, 2.0], [3.0, 6.0]]
    assert list(failures) == [2] and "not finite" in str(failures[2])


def _job(index: int, replacements: dict[str, str] | None = None, keys: dict[str, str] | None = None) -> Job:
    system = read_ssd(PAPER_SYSTEM)
    spec = RunSpec(index, f"r{index:04d}", (), (("plant.seed", index),), tuple((replacements or {}).items()))
    task = RunTask(spec, Experiment(str(PAPER_SYSTEM), stop_time=STOP), system, dict(replacements or {}))
    identifiers = [Path(c.source).stem for c in system.components] + \
        [Path(p).stem for p in (replacements or {}).values()]
    identities = {i: _project_key(i) for i in identifiers} | (keys or {})
    return Job(spec, task, identities, digest="paper")


@pytest.mark.parametrize("replacements, keys, reason", [
    ({}, {"SubjugatorPlant": "0123/SubjugatorPlant.fmu"}, "is not the project's own build"),
    ({"controller": str(FMU_DIRECTORY / "SubjugatorHILProxy.fmu")}, {}, "talks to a controller outside"),
    ({"controller": "/elsewhere/ThirdPartyController.fmu"}, {}, "not one of the project's FMUs"),
])
def test_runs_that_cannot_be_batched_go_apart_with_their_reason(replacements, keys, reason) -> None:
    jobs = [_job(i) for i in range(5)] + [_job(5, replacements, keys)]
    batched, apart = batches(jobs, size=2)
    assert [[j.spec.index for j in b] for b in batched] == [[0, 1], [2, 3], [4]]
    (said, (job,)), = apart.items()
    assert reason in said and job.spec.index == 5
    assert why_not_batched(jobs[0]) == ""


def _table(out: Path) -> str:
    return (out / "table.csv").read_text(encoding="utf-8")


def test_the_ensemble_executor_gives_the_process_executors_table_locally_and_on_dask(tmp_path, capfd) -> None:
    """A sweep through --executor ensemble, on local run processes and as Dask tasks (a
    batch each), writes the table the process executor writes, bit for bit."""
    from distributed import LocalCluster

    from subjugator.cli.main import main

    grid = ["sweep", "--system", str(PAPER_SYSTEM), "--grid", "plant.hydro_scale=1,2", "--grid",
            "controller=smc,pd", "--seeds", "2", "--stop-time", "2", "--tracking-bound", "inf", "--no-plots"]
    assert main([*grid, "--workers", "2", "--out", str(tmp_path / "process")]) == 0
    assert main([*grid, "--workers", "2", "--executor", "ensemble", "--batch-size", "3",
                 "--out", str(tmp_path / "ensemble")]) == 0
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                      local_directory=str(tmp_path / "dask")) as cluster:
        assert main([*grid, "--executor", "ensemble", "--scheduler", cluster.scheduler_address,
                     "--out", str(tmp_path / "dask-ensemble")]) == 0
    assert "step in run processes of their own" not in capfd.readouterr().err
    expected = _table(tmp_path / "process")
    assert len(expected.splitlines()) == 9
    assert _table(tmp_path / "ensemble") == expected
    assert _table(tmp_path / "dask-ensemble") == expected

"""System identification (orchestration/identification/): on a noise-free simulated run the
parameters are recovered; a degree of freedom that is not excited is refused by name and no
.ssv is written; the .ssv round-trips with its uncertainties."""
from __future__ import annotations

import numpy as np
import pytest

from subjugator.fmus.common.vehicle import DOF, NOMINAL
from subjugator.identification import model, output_error
from subjugator.identification.identify import IdentificationRefused, check_excitation, parameter_values
from subjugator.identification.records import MEASURED, Record
from subjugator.ssp.parameter_values import read_ssv, write_ssv

STEP = 0.01
#: A true vehicle unlike the start: every drag and added mass off by 10-40 %, damping, trim, lag.
TRUE = {**{f"added_mass_{d}": 1.25 * a for d, a in zip(DOF, NOMINAL.added_mass)},
        **{f"drag_{d}": 0.8 * c for d, c in zip(DOF, NOMINAL.drag)},
        **{f"linear_damping_{d}": 0.1 * c for d, c in zip(DOF, NOMINAL.drag)},
        "buoyancy_ratio": 1.004, "cg_x": 0.004, "cg_y": 0.0, "cg_z": 0.02,
        "thruster_time_constant": 0.1, "reverse_thrust_ratio": 0.85}


def true_vector() -> np.ndarray:
    theta = model.start_vector()
    for name, value in TRUE.items():
        theta[model.INDEX[name]] = value
    return theta


def commands(seconds: float, silent: tuple[str, ...] = (), seed: int = 4) -> np.ndarray:
    """Open-loop motor forces: a held random level per DOF every 1.5 s about an offset in
    u, v, w and r (none over the first 1.5 s), mapped to the motors by B^-1 (eq 14);
    ``silent`` DOFs get none."""
    rng = np.random.default_rng(seed)
    rows = int(round(seconds / STEP)) + 1
    hold = int(round(1.5 / STEP))
    peak = np.array([60.0, 60.0, 60.0, 3.0, 10.0, 10.0])
    offset = np.array([40.0, 25.0, 20.0, 0.0, 0.0, 3.0])
    levels = rng.uniform(-1.0, 1.0, (rows // hold + 1, 6)) * peak + offset
    levels[0] = 0.0                   # from rest: the thrusters start settled
    tau = np.repeat(levels, hold, axis=0)[:rows]
    for d in silent:
        tau[:, DOF.index(d)] = 0.0
    from subjugator.fmus.common.vehicle import allocation_matrix
    return tau @ np.linalg.inv(allocation_matrix(NOMINAL)).T


def simulated_record(theta: np.ndarray, forces: np.ndarray, name: str = "simulated") -> Record:
    """A noise-free record of the model's own states: every sensor at every row (the DVL at 5 Hz)."""
    start = np.zeros(12)
    start[8] = 5.0
    states, _ = model.Simulator(theta, STEP).run(start, forces)
    time = np.arange(len(forces)) * STEP
    values = {q: states[:, model.STATE_INDEX[q]].copy() for q in MEASURED}
    every = np.arange(len(time))
    samples = {q: every[1:] for q in MEASURED}
    for q in ("u", "v", "w"):
        samples[q] = every[::20][1:]
        held = np.repeat(values[q][::20], 20)[:len(time)]
        values[q] = held
    return Record(name, time, forces, samples, values, {q: f"simulated.{q}" for q in MEASURED})


@pytest.fixture(scope="module")
def record() -> Record:
    return simulated_record(true_vector(), commands(40.0))


def test_noise_free_run_recovers_the_hydrodynamic_parameters(record):
    truth = true_vector()
    names = [f"{kind}_{d}" for kind in ("added_mass", "drag", "linear_damping") for d in "uvwr"] + \
        ["buoyancy_ratio", "thruster_time_constant", "reverse_thrust_ratio"]
    free = [model.INDEX[n] for n in names]
    start = truth.copy()
    for i in free:                                   # 30 % off (the trim from 1.0)
        start[i] = 1.0 if model.NAMES[i] == "buoyancy_ratio" else 1.3 * truth[i] + 0.1 * model.PARAMETERS[i].scale
    fit = output_error.fit([record], start, free, window=4.0, block=60.0, max_nfev=25)
    for i in free:
        assert fit.theta[i] == pytest.approx(truth[i], rel=0.01, abs=1e-4), model.NAMES[i]
    gyro_biases = fit.nuisances[0].biases[:3]       # (the compass bias acts only through a current)
    assert np.all(np.abs(gyro_biases) < 1e-5)
    assert np.all(np.abs(fit.nuisances[0].currents) < 1e-4)


@pytest.fixture(scope="module")
def surge_only_run(tmp_path_factory):
    """20 s of systems/realistic.ssd flying a surge chirp alone (closed loop): the controller
    holds sway, heave, roll and pitch, so nothing excites them."""
    from subjugator.identification import experiments
    folder = tmp_path_factory.mktemp("surge_only") / "run"
    spec = {"duration": 20.0, "ramp": 2.0,
            "channels": [{"dof": "u", "signal": "chirp", "amplitude": 0.1, "offset": 0.2, "f0": 0.1, "f1": 0.4},
                         {"dof": "r", "signal": "chirp", "amplitude": 10.0, "f0": 0.1, "f1": 0.4}]}
    experiments.fly("surge_only", spec, folder, seed=2)
    return folder


def test_unexcited_degree_of_freedom_is_refused_by_name(surge_only_run):
    from subjugator.identification.records import read_record
    quiet = read_record(surge_only_run)
    with pytest.raises(IdentificationRefused) as refused:
        check_excitation([quiet], {})
    text = str(refused.value)
    for d in "vwpq":
        for kind in ("added_mass", "drag", "linear_damping"):
            assert f"{kind}_{d}" in text
    assert "drag_u" not in text and "drag_r" not in text and "no .ssv written" in text
    held = {f"{k}_{d}": 0.0 for k in ("added_mass", "drag", "linear_damping") for d in "vwpq"}
    check_excitation([quiet], held)                   # held parameters are not asked of the data


def test_identify_command_refuses_and_writes_no_ssv(surge_only_run, tmp_path, capsys):
    from subjugator.cli.main import main
    out = tmp_path / "identified"
    assert main(["identify", str(surge_only_run), "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and error[0].startswith("subjugator identify: refused: no excitation in v, w, p, q")
    assert not (out / "identified.ssv").exists()


def test_ssv_round_trips_values_and_sigmas(tmp_path, record):
    from subjugator.identification.identify import Identification
    theta = true_vector()
    sigma = 0.01 * np.abs(theta)
    fit = output_error.Fit(theta, sigma, np.eye(len(theta)), list(range(len(theta))), [], {}, {}, 0)
    values = parameter_values(Identification([record], fit, {"cg_y": 0.0}, {}))
    write_ssv("identified", values, tmp_path / "identified.ssv")
    read = {v.name: v for v in read_ssv(tmp_path / "identified.ssv")}
    assert read["drag_u"].value == theta[model.INDEX["drag_u"]]
    assert float(read["drag_u"].annotations["sigma"]) == pytest.approx(sigma[model.INDEX["drag_u"]])
    assert read["drag_u"].unit == "kg/m"
    assert read["cg_y"].annotations["source"].startswith("fixed")
    assert read["mass"].value == NOMINAL.mass

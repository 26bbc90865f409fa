"""The compiled kernels compute what their Python sources compute.

Every ``#pythran export``-ed function of the three kernels is called with
the same random arguments on the Pythran twin (the one the FMUs ship) and
on the source (the fallback), and the results must agree to round-off.
This is what caught Pythran 0.19 dropping a call whose result was unused
(the pitch check), skipping a NaN in np.max, and mis-evaluating a
transposed view inside a broadcast product.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from subjugator.fmus.common import compiled, kinematics, plant_effects
from subjugator.fmus.common import plant_effects_kernel as plant_effects_kernel_source
from subjugator.fmus.common import rigid_body_kernel as rigid_body_kernel_source
from subjugator.fmus.common.measurement import ANGLE_MEASUREMENTS, MEASURED_INDEX, NOISE_STD, MEASURED_STATES
from subjugator.fmus.common.vehicle import NOMINAL, VehicleDynamics
from subjugator.fmus.controller import sliding_law_kernel as sliding_law_kernel_source
from subjugator.fmus.controller import sliding_mode
from subjugator.fmus.estimator import adaptive_kalman, adaptive_presets, kalman
from subjugator.fmus.estimator import adaptive_flow_kernel as adaptive_flow_kernel_source
from subjugator.fmus.estimator import adaptive_flow_kernel_prediction
from subjugator.fmus.estimator import kalman_flow_kernel as kalman_flow_kernel_source
from subjugator.fmus.plant import paper_plant_kernel as paper_plant_kernel_source
from subjugator.fmus.plant import plant_stepping_fmu

KERNELS = {"rigid_body_kernel": (rigid_body_kernel_source, kinematics.rigid_body_kernel),
           "kalman_flow_kernel": (kalman_flow_kernel_source, kalman.kalman_flow_kernel),
           "sliding_law_kernel": (sliding_law_kernel_source, sliding_mode.sliding_law_kernel),
           "adaptive_flow_kernel": (adaptive_flow_kernel_source, adaptive_kalman.adaptive_flow_kernel),
           "plant_effects_kernel": (plant_effects_kernel_source, plant_effects.plant_effects_kernel),
           "paper_plant_kernel": (paper_plant_kernel_source, plant_stepping_fmu.paper_plant_kernel)}


@pytest.fixture(scope="module", params=sorted(KERNELS))
def kernel(request):
    source, twin = KERNELS[request.param]
    assert compiled.backend(twin) == "pythran", (
        f"{compiled.describe(twin)}: build the kernels first (make build, or "
        "python -m subjugator.build.kernels)")
    return request.param, source, twin


def _vehicle_arguments(rng: np.random.Generator) -> tuple:
    dynamics = VehicleDynamics(NOMINAL, current_ned=rng.normal(0.0, 0.3, 3))
    return dynamics.drag, dynamics.inverse_mass, dynamics.added_mass, dynamics.current_ned


def _state(rng: np.random.Generator) -> np.ndarray:
    state = rng.normal(0.0, 0.5, 12)
    state[10] = rng.uniform(-1.4, 1.4)          # pitch away from +-90 deg
    return state


def _commands(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Motor commands from tau, some beyond thrust_max (no draw: the other arguments stay
    those drawn before these cases existed), and the allocation B."""
    dynamics = VehicleDynamics(NOMINAL)
    return 2.0 * dynamics.tau_to_thrust(tau), dynamics.allocation


#: Each batched export (its leading axis the run, fmus/common/ensemble_models.py): the
#: per-step export it calls for each run, and that export's arguments that are per run
#: (stacked); the others are shared, and the filter's workspace is the batch's own.
BATCHED = {"paper_plant_kernel": ("paper_step_batch", "paper_step", (0, 1, 2, 3, 6, 7, 8, 9, 10, 11), 14),
           "sliding_law_kernel": ("sliding_mode_outputs_batch", "sliding_mode_outputs",
                                  (0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12), 13),
           "kalman_flow_kernel": ("filter_step_batch", "filter_step_into", (0, 1, 2, 4, 5, 6, 7, 8, 9, 10, 11), 14)}
RUNS = 3


def _runs(name: str) -> list[tuple]:
    """The per-step export's arguments of RUNS runs, drawn apart (no draw from the cases' rng)."""
    _, single, _, _ = BATCHED[name]
    return [dict(_single_cases(name, np.random.default_rng(900 + r)))[single] for r in range(RUNS)]


def _batch_arguments(name: str, runs: list[tuple]) -> tuple:
    _, _, per_run, count = BATCHED[name]
    return tuple(np.ascontiguousarray(np.array([np.asarray(run[i], float) for run in runs]))
                 if i in per_run else runs[0][i] for i in range(count))


def _cases(name: str, rng: np.random.Generator) -> list[tuple[str, tuple]]:
    cases = _single_cases(name, rng)
    if name in BATCHED:
        cases.append((BATCHED[name][0], _batch_arguments(name, _runs(name))))
    return cases


def _single_cases(name: str, rng: np.random.Generator) -> list[tuple[str, tuple]]:
    """(function name, arguments) for every exported function of the kernel."""
    state, tau = _state(rng), rng.normal(0.0, 50.0, 6)
    drag, inverse_mass, added_mass, current = _vehicle_arguments(rng)
    commands, allocation = _commands(tau)
    measured, angles_measured = MEASURED_INDEX.astype(np.int64), ANGLE_MEASUREMENTS.astype(np.int64)
    angles = tuple(float(a) for a in rng.uniform(-3.0, 3.0, 3))
    if name == "rigid_body_kernel":
        return [("wrap_angle", (float(rng.uniform(-20, 20)),)),
                ("rotation_rows", angles),
                ("euler_rate_rows", (angles[0], float(state[10]))),
                ("euler_rate_inverse_rows", angles[:2]),
                ("euler_rate_inverse_dot_rows", (*angles[:2], *rng.normal(size=2).tolist())),
                ("pose_rate", (state[6:].copy(), state[:6].copy())),
                ("body_acceleration", (state, tau, drag, inverse_mass, added_mass, current)),
                ("state_derivative", (state, tau, drag, inverse_mass, added_mass, current)),
                ("rk4_steps", (state, tau, 0.005, 3, drag, inverse_mass, added_mass, current)),
                ("pose_rate_jacobian", (state[6:].copy(), state[:6].copy())),
                ("state_jacobian", (state, drag, inverse_mass))]
    if name == "kalman_flow_kernel":
        root = rng.normal(size=(12, 12))
        covariance = root @ root.T * 1e-3 + np.eye(12) * 1e-4
        a = rigid_body_kernel_source.state_jacobian(state, drag, inverse_mass)
        process = np.diag(rng.uniform(1e-6, 1e-4, 12))
        variance = np.array([NOISE_STD[n] for n in MEASURED_STATES]) ** 2
        measurement = state[MEASURED_INDEX] + rng.normal(0.0, 0.02, 8)
        return [("lyapunov_flow", (a, covariance, process, 0.01)),
                ("predict", (state, covariance, tau, 0.01, drag, inverse_mass, added_mass, current,
                             process)),
                ("correct", (state, covariance, measurement, variance,
                             MEASURED_INDEX.astype(np.int64), ANGLE_MEASUREMENTS.astype(np.int64))),
                ("step", (state, covariance, tau, 0.01, measurement, drag, inverse_mass, added_mass, current,
                          process, variance, MEASURED_INDEX.astype(np.int64),
                          ANGLE_MEASUREMENTS.astype(np.int64))),
                ("filter_step_into", (state, covariance, np.concatenate([measurement, commands]).tolist(), 0.01,
                                      NOMINAL.thrust_max, allocation, drag, inverse_mass, added_mass, current,
                                      process, variance, measured, angles_measured,
                                      kalman_flow_kernel_source.workspace(12))),
                ("workspace", (12,))]
    if name == "paper_plant_kernel":
        noise_std = np.array([NOISE_STD[n] for n in MEASURED_STATES])
        return [("paper_step", (state.tolist(), commands.tolist(), NOMINAL.thrust_max, allocation, 0.005, 2, drag, inverse_mass,
                                added_mass, current, noise_std, np.sin(np.arange(8.0) + state[0]),
                                measured, angles_measured))]
    if name == "adaptive_flow_kernel":
        config = adaptive_presets.PRESETS[int(rng.integers(0, 3))]
        ekf = adaptive_kalman.AdaptiveEKF(config, NOMINAL, np.array([NOISE_STD[n] for n in MEASURED_STATES]),
                                          0.01, np.zeros(12), np.full(12, 0.05))
        x = rng.normal(0.0, 0.3, ekf.n)
        x[:12] = state
        root = rng.normal(size=(ekf.n, ekf.n))
        covariance = root @ root.T * 1e-3 + np.eye(ekf.n) * 1e-5
        c = ekf.config
        rows = np.sort(rng.choice(11, size=int(rng.integers(1, 12)), replace=False))
        z = rng.normal(0.0, 0.3, len(rows))
        # n x 0 without consider parameters; a stream of its own, so that the other arguments
        # are drawn as before it existed (a new draw here moved a later trial onto pitch -90 deg)
        sensitivity = np.random.default_rng(rows).normal(0.0, 0.1, ekf.sensitivity.shape)
        predict = (x, covariance, rng.normal(0.0, 60.0, 6), rng.normal(0.0, 30.0, 6),
                   float(rng.choice([0.01, 0.3])), *ekf.model(), int(c.statistical_drag), ekf.allocation,
                   ekf.thrust_max,
                   float(rng.choice([0.0, 0.08])), ekf.q_diagonal, c.thrust_uncertainty,
                   c.thrust_error_time, sensitivity, ekf.consider_dof)
        measurement = np.zeros(11)
        measurement[rows] = z
        # now and then no row fused (a stream of its own, as the sensitivity's)
        fused = rows if np.random.default_rng(len(rows)).random() < 0.7 else rows[:0]
        # the velocity variances of the drag's statistical gain: a stream of their own, as the sensitivity's
        variance = np.abs(np.random.default_rng(ekf.n).normal(0.0, 0.01, 6))
        return [("jacobian", (x, tau, *ekf.model(), variance)),
                ("predict", predict),
                ("step", (*predict, measurement, fused, ekf.row_state[fused], ekf.row_bias[fused],
                          ekf.row_variance[fused], ekf.row_wrap[fused], ekf.gain_mask, ekf.consider_covariance,
                          ekf._take, ekf._present)),
                ("update", (x, covariance, z, ekf.row_state[rows], ekf.row_bias[rows], ekf.row_variance[rows],
                            ekf.row_wrap[rows], ekf.gain_mask, sensitivity)),
                ("outputs", (x, covariance, sensitivity, ekf.consider_covariance, ekf._take, ekf._present,
                             float(z @ z)))]
    if name == "plant_effects_kernel":
        values = {"cg_x": float(rng.normal(0, 0.01)), "cg_y": float(rng.normal(0, 0.01)),
                  "cg_z": float(rng.uniform(0, 0.03)), "buoyancy_ratio": float(rng.uniform(0.99, 1.01)),
                  "coriolis": int(rng.integers(0, 2)),
                  **{f"linear_damping_{d}": float(rng.uniform(0, 50)) for d in "uvwpqr"}}
        dynamics = VehicleDynamics(NOMINAL)
        model = plant_effects.full_model(NOMINAL.mass, NOMINAL.inertia, dynamics.added_mass, drag,
                                         dynamics.allocation, values)
        x = np.concatenate((state, rng.normal(0.0, 40.0, 6)))
        target = rng.normal(0.0, 40.0, 6)
        lag = float(rng.choice([0.0, 0.1]))
        propeller_on = bool(rng.integers(0, 2))
        propeller = np.array([0.033, 1e-3]) if propeller_on else np.zeros(0)     # C_q / J, C_t
        disturbance = rng.normal(0.0, 5.0, 6)
        arguments = (model.allocation, disturbance, model.drag, model.linear_damping, model.mass_inverse,
                     model.m_rb, model.added_mass, model.coriolis, model.restoring, current)
        flags = rng.integers(0, 2, 8)
        flags[7] = int(propeller_on)
        settings = np.array([130.0, float(rng.choice([0.0, 2.0])), float(rng.choice([1.0, 0.8])), 0.005,
                             lag, 0.999, 0.002, 1e-4, 2e-4, 0.1, -0.05, 0.033, 1e-3])
        environment = rng.normal(0.0, 0.01, 6)
        positions = (MEASURED_INDEX.astype(np.int64), ANGLE_MEASUREMENTS.astype(np.int64))
        biased = np.array([2, 3, 4, 7], dtype=np.int64)
        noise_std, noise = rng.uniform(0.0, 0.05, 8), rng.standard_normal(8)
        step = (x, 1.4 * target, 2, settings, flags, environment, rng.normal(0.0, 5.0, 6), rng.standard_normal(2),
                rng.standard_normal(4), noise, current, model.allocation, model.drag, model.linear_damping,
                dynamics.inverse_mass, model.mass_inverse, model.m_rb, model.added_mass, model.coriolis,
                model.restoring, noise_std, *positions, biased)
        periods = rng.choice([0.0, 0.01, 0.05, 0.2], 6)
        group_of = plant_stepping_fmu.GROUP_OF
        uniform = rng.uniform(0.0, 1.0, 6) if rng.integers(0, 2) else np.zeros(0)
        sampling = (float(rng.uniform(0.0, 1.0)), periods, rng.integers(1, 20, 6), rng.normal(0.0, 1.0, 8),
                    rng.integers(0, 50, 6), uniform, rng.uniform(0.0, 0.3, 6), group_of)
        step = step + sampling
        return [("effects_derivative", (x, target, lag, propeller, *arguments)),
                ("effects_rk4", (x, target, 0.005, 3, lag, propeller, *arguments)),
                ("effects_step", step),
                ("sample_groups", (noise, *sampling[:7], group_of, int(flags[6]))),
                ("measurements", (state, environment, noise_std, noise, *positions, biased, int(flags[5])))]
    assert name == "sliding_law_kernel"
    references = tuple(rng.normal(0.0, 0.5, 6) for _ in range(3))
    gains = tuple(np.asarray(g, float) for g in (sliding_mode.LAMBDA, sliding_mode.ETA, sliding_mode.PHI))
    dynamics = VehicleDynamics(NOMINAL)
    demand = rng.normal(0.0, 150.0, 6)
    return [("body_frame_errors", (state, *references)),
            ("sliding_mode", (state, *references, *gains, dynamics.mass_diagonal, dynamics.added_mass,
                              dynamics.drag, sliding_mode.UNCERTAINTY_BOUND,
                              dynamics.allocation_inverse, float(NOMINAL.thrust_max),
                              int(rng.integers(0, 4)), float(rng.choice([0.0, 0.5, 2.0])),
                              float(rng.choice([0.0, 0.3])))),
            ("sliding_mode_outputs", (np.concatenate([*references, state]).tolist(), *gains,
                                      dynamics.mass_diagonal, dynamics.added_mass, dynamics.drag,
                                      sliding_mode.UNCERTAINTY_BOUND, dynamics.allocation_inverse,
                                      float(NOMINAL.thrust_max), int(rng.integers(0, 4)),
                                      float(rng.choice([0.0, 0.5, 2.0])), float(rng.choice([0.0, 0.3])))),
            ("layer_switch", (float(rng.normal()), float(rng.choice([0.0, 0.02, 0.5])))),
            ("allocate", (demand, dynamics.allocation_inverse, float(NOMINAL.thrust_max),
                          int(rng.integers(0, 4)))),
            ("motor_groups", (dynamics.allocation_inverse,))]


#: The exports that write into some of their arguments (by position): the result of a
#: call is then those arguments as well as what it returns.
WRITES_INTO = {"filter_step_into": (0, 1),      # x^ and P (and its workspace, scratch)
               "filter_step_batch": (0, 1)}     # every run's x^ and P


def _assert_close(compiled_result, source_result, where: str) -> None:
    if isinstance(source_result, tuple):
        assert isinstance(compiled_result, tuple) and len(compiled_result) == len(source_result), where
        for i, (c, s) in enumerate(zip(compiled_result, source_result)):
            _assert_close(c, s, f"{where}[{i}]")
        return
    np.testing.assert_allclose(np.asarray(compiled_result, float), np.asarray(source_result, float),
                               rtol=1e-11, atol=1e-13, err_msg=where)


def test_every_exported_function_is_covered(kernel) -> None:
    name, source, _ = kernel
    text = open(source.__file__).read()
    exported = {line.split()[2].split("(")[0] for line in text.splitlines()
                if line.startswith("#pythran export")}
    assert exported == {function for function, _ in _cases(name, np.random.default_rng(0))}


def test_compiled_twin_equals_the_source(kernel) -> None:
    name, source, twin = kernel
    rng = np.random.default_rng(20261215)
    for trial in range(25):
        for function, arguments in _cases(name, rng):
            given = tuple(_copy(a) for a in arguments)
            copies = tuple(_copy(a) for a in arguments)
            expected = getattr(source, function)(*arguments)
            found = getattr(twin, function)(*copies)
            written = WRITES_INTO.get(function, ())
            where = f"{name}.{function}, trial {trial}"
            _assert_close((found, *(copies[i] for i in written)), (expected, *(arguments[i] for i in written)),
                          where)
            for position, (original, copy, before) in enumerate(zip(arguments, copies, given)):
                # neither modifies its other arguments (a workspace, a tuple, is scratch)
                if isinstance(original, (np.ndarray, list)) and position not in written:
                    np.testing.assert_array_equal(original, before, err_msg=where)
                    np.testing.assert_array_equal(copy, before, err_msg=where)


def _copy(argument):
    if isinstance(argument, (np.ndarray, list)):
        return argument.copy()
    if isinstance(argument, tuple):                  # a workspace: a tuple of matrices
        return tuple(a.copy() for a in argument)
    return argument


@pytest.mark.parametrize("theta", [math.pi / 2, -math.pi / 2 + 1e-3])
def test_both_refuse_the_singular_pitch_alike(theta: float) -> None:
    eta, nu = np.array([0.0, 0.0, 0.0, 0.1, theta, 0.2]), np.ones(6)
    for module in (rigid_body_kernel_source, kinematics.rigid_body_kernel):
        for call in (lambda: module.euler_rate_rows(0.1, theta), lambda: module.pose_rate(eta, nu),
                     lambda: module.pose_rate_jacobian(eta, nu)):
            with pytest.raises(ArithmeticError, match=r"pitch = -?\d+\.\d{3} deg is within 0\.57 deg"):
                call()


def test_both_refuse_a_non_finite_jacobian_alike() -> None:
    a = np.eye(12)
    a[3, 4] = np.nan
    for module in (kalman_flow_kernel_source, kalman.kalman_flow_kernel):
        with pytest.raises(FloatingPointError, match="not finite"):
            module.lyapunov_flow(a, np.eye(12), np.zeros((12, 12)), 0.01)
    assert a.shape == (12, 12)
    with pytest.raises(FloatingPointError, match="not finite"):
        adaptive_flow_kernel_prediction.transition_top(a, 0.01, np.zeros(12))


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_the_per_step_calls_refuse_a_non_finite_input_alike(bad: float) -> None:
    """The three calls that check their FMU's Real inputs (kernel_checks_real_inputs)
    raise ValueError, compiled and interpreted, before they write anything."""
    rng = np.random.default_rng(21)
    calls = (("kalman_flow_kernel", "filter_step_into", 2), ("sliding_law_kernel", "sliding_mode_outputs", 0),
             ("paper_plant_kernel", "paper_step", 1))
    for name, function, position in calls:
        source, twin = KERNELS[name]
        for module in (source, twin):
            arguments = list(dict(_cases(name, rng))[function])
            inputs = list(arguments[position])
            inputs[int(rng.integers(0, len(inputs)))] = bad
            arguments[position] = inputs
            untouched = [_copy(a) for a in arguments]
            with pytest.raises(ValueError, match="not finite"):
                getattr(module, function)(*arguments)
            for argument, copy in zip(arguments[:2], untouched[:2]):   # (x^ and P of the filter)
                np.testing.assert_array_equal(argument, copy)


def test_the_adaptive_step_is_predict_update_outputs_to_the_bit() -> None:
    """adaptive_flow_kernel.step (the FMU's one call a step) is predict, then update if a
    row is fused, then outputs, exactly, compiled and interpreted."""
    rng = np.random.default_rng(17)
    for module in (adaptive_flow_kernel_source, adaptive_kalman.adaptive_flow_kernel):
        for _ in range(10):
            cases = dict(_cases("adaptive_flow_kernel", rng))
            arguments = cases["step"]
            predict_arguments, (measurement, rows, *rows_model, gain_mask, consider, take, present) = (
                arguments[:24], arguments[24:])
            x, p, thrust, sensitivity = module.predict(*predict_arguments)
            nis = 0.0
            if len(rows):
                x, p, nis, sensitivity = module.update(x, p, measurement[rows], *rows_model, gain_mask,
                                                       sensitivity)
            expected = (x, p, thrust, sensitivity, nis,
                        module.outputs(x, p, sensitivity, consider, take, present, nis))
            for e, f in zip(expected, module.step(*arguments)):
                np.testing.assert_array_equal(f, e)


def test_the_filter_step_is_predict_then_correct_to_the_bit() -> None:
    """kalman_flow_kernel.step (the FMU's one call a step) is predict, then correct, exactly."""
    rng = np.random.default_rng(16)
    for module in (kalman_flow_kernel_source, kalman.kalman_flow_kernel):
        for _ in range(10):
            (_, (state, covariance, tau, h, *vehicle, process)), (_, (_, _, z, variance, measured, angles)) = [
                case for case in _cases("kalman_flow_kernel", rng) if case[0] in ("predict", "correct")]
            predicted = module.predict(state, covariance, tau, h, *vehicle, process)
            expected = module.correct(*predicted, z, variance, measured, angles)
            found = module.step(state, covariance, tau, h, z, *vehicle, process, variance, measured, angles)
            for e, f in zip(expected, found):
                np.testing.assert_array_equal(f, e)


def test_the_filter_step_from_inputs_is_the_step_of_the_clipped_thrust_to_the_bit() -> None:
    """kalman_flow_kernel.filter_step_into (the EKF FMU's call) is step with tau = B sat(f), B f
    summed as VehicleDynamics.thrust_to_tau sums it, written into x^ and P, whatever the
    workspace held before; it returns [x^, diag(P)]."""
    rng = np.random.default_rng(18)
    dynamics = VehicleDynamics(NOMINAL)
    for module in (kalman_flow_kernel_source, kalman.kalman_flow_kernel):
        assert len(module.workspace(12)) == kalman_flow_kernel_source.SLOTS
        work = tuple(rng.normal(size=(12, 12)) for _ in module.workspace(12))    # stale scratch
        for _ in range(10):
            arguments = dict(_cases("kalman_flow_kernel", rng))["filter_step_into"]
            state, covariance, inputs, h, thrust_max, _, *vehicle, process, variance, measured, angles, _ = arguments
            tau = dynamics.thrust_to_tau(np.clip(inputs[8:], -thrust_max, thrust_max))
            expected = module.step(state, covariance, tau, h, np.array(inputs[:8]), *vehicle, process, variance,
                                   measured, angles)
            outputs = module.filter_step_into(*arguments[:-1], work)
            for e, f in zip(expected, (state, covariance)):
                np.testing.assert_array_equal(f, e)
            assert outputs == state.tolist() + np.diag(covariance).tolist()


@pytest.mark.parametrize("name", sorted(BATCHED))
def test_a_batch_is_its_runs_one_by_one_to_the_bit(name: str) -> None:
    """Row r of a batched export is the per-step export (the FMU's call) on run r, to the bit,
    compiled: the one source of the equations, whatever the batch (here with run 0's shared
    arguments, which every run of a batch has)."""
    twin = KERNELS[name][1]
    batch, single, per_run, count = BATCHED[name]
    runs = [tuple(run[i] if i in per_run else _runs(name)[0][i] for i in range(len(run))) for run in _runs(name)]
    arguments = _batch_arguments(name, runs)
    found = getattr(twin, batch)(*arguments)
    assert found.shape[0] == RUNS
    for r, run in enumerate(runs):
        alone = tuple(_copy(a) for a in run)
        expected = getattr(twin, single)(*alone)
        np.testing.assert_array_equal(found[r], np.asarray(expected, float), err_msg=f"{name}, run {r}")
        for i in WRITES_INTO.get(batch, ()):
            np.testing.assert_array_equal(arguments[i][r], alone[i], err_msg=f"{name}, run {r}, argument {i}")
    assert not np.array_equal(found[0], found[1]), "the runs must differ"

"""The adaptive, multi-rate EKF of SubjugatorAdaptiveEKF: state layout and one step (its
presets: adaptive_presets.py).

Unlike the paper's EKF, it is not the plant's twin: its model is the nominal vehicle the
controller uses (the FMU's ``nominal_*`` parameters), augmented with what a real
vehicle may do differently, and it reads nothing of the plant but the sensors
and the commanded forces (docs/interfaces.md).  The equations are in the kernel
fmus/estimator/adaptive_flow_kernel.py and its parts; docs/equations.md lists them.

State (``AdaptiveEKF.names``): the paper's twelve (eq 2), then

* ``log_scale`` (one factor on every axis' added mass and drag; observable from
  the heave and yaw-rate responses to known thrust), or ``log_drag_{u,v,w,r}``
  and ``log_added_{u,v,w,r}`` (per axis; observable only with the DVL);
* ``current_north``, ``current_east`` (m/s, NED; observable only with the DVL);
* ``gyro_bias_{p,q,r}`` (rad/s), ``compass_bias`` (rad), ``force_bias_{w,p,q}``
  (N, N.m: weight minus buoyancy, the CG offset's moments);
* ``disturbance_{u..r}`` (N, N.m): the plants' band-limited unmodelled forces as
  first-order Gauss-Markov states (a shaping filter), where a preset models them so
  rather than as white acceleration noise.

Three design choices carry the results (each found by a measured failure in the
prototype, docs/design/realism-prototype.md):

1. constant scales (no random walk): a vehicle's hydrodynamics do not change over
   a dive, and an EKF's parameter estimate driven by noise-excited steady motion
   is biased (Ljung, IEEE TAC 24(1), 1979); a walk lets that bias accumulate;
2. Schmidt consider states for what is not observable or not excited (the
   compass bias; the added-mass scales with the DVL): kept in x and P with
   their correlations, but never corrected (their rows of K are zero; the
   Joseph form keeps P exact for that gain).  Without a DVL (preset 0) the surge
   and sway drag are only *considered* in the reported covariance (Bierman's
   consider analysis, see ``consider_drag``): as Schmidt states their
   correlations steered the gain, 34 m off a third party's plant after 150 s (prior 0.3)
   against 1.0 m without them;
3. thrust-proportional process noise (DVL presets): each motor's actual thrust
   differs from the preset's motor curve (``reverse_thrust_ratio``) by a fraction k
   (lag error, dead zone, the curve's own error), a Gauss-Markov error of sigma k f and time constant T_f, taken as
   white with its low-frequency density 2 (k f)^2 T_f, mapped by M^-1 B.

Measurements, all linear: ``w``, ``[p q r] + b_g``, ``z``, ``[roll pitch]``,
``yaw + b_psi`` (residual wrapped), DVL ``[u v w]`` (body frame, over ground).
Each group is fused only when it is new (the FMU compares the plant's sample
counters), all new samples of a step in one update.
"""
from __future__ import annotations

import numpy as np

from ..common.compiled import compiled_or_source, substitute_helpers
from ..common.kinematics import singular_pitch
from ..common.measurement import GROUP_NAMES, MEASURED_STATES, SENSOR_GROUPS
from ..common.vehicle import DOF, STATE_NAMES, VehicleParameters, allocation_matrix
from . import adaptive_flow_kernel as _adaptive_flow_kernel_source
from .adaptive_flow_kernel_noise import thrust_and_noise
from .adaptive_presets import SPLIT_SCALES, AdaptiveConfig

adaptive_flow_kernel = compiled_or_source(_adaptive_flow_kernel_source)
if adaptive_flow_kernel is _adaptive_flow_kernel_source:
    # Interpreted, numpy's product and solver replace the written-out loops of the kernel
    # and its parts (there for the BLAS-free compiled twin): the same mathematics, one call each.
    substitute_helpers(_adaptive_flow_kernel_source, {"matmul": np.matmul, "solve_spd": np.linalg.solve})

#: The rows of the measurement vector each sensor group fills (GROUP_NAMES' order): the
#: sensor groups' [w p q r z roll pitch yaw] (eq 35, the plant's *_meas) then the DVL's [u v w].
GROUP_ROWS = {**SENSOR_GROUPS, "dvl": (8, 9, 10)}
#: The state each measurement row observes (paper eq 35 selection, plus the DVL's u v w).
ROW_STATE = tuple(STATE_NAMES.index(n) for n in MEASURED_STATES) + (0, 1, 2)
#: The group of each row (index into GROUP_NAMES).
ROW_GROUP = tuple(GROUP_NAMES.index(g) for row in range(11) for g in GROUP_NAMES if row in GROUP_ROWS[g])
#: Rows whose residual is an angle difference (wrapped).
ROW_WRAPS = (0, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0)

#: Every augmented state any preset can have, in output order, with its unit.
AUGMENTED_UNITS = ({"log_scale": "1"} | {s[0]: "1" for s in SPLIT_SCALES}
                   | {"current_north": "m/s", "current_east": "m/s"}
                   | {f"gyro_bias_{a}": "rad/s" for a in "pqr"} | {"compass_bias": "rad"}
                   | {"force_bias_w": "N", "force_bias_p": "N.m", "force_bias_q": "N.m"})
AUGMENTED_MEANINGS = {
    "log_scale": "natural log of the one factor on every axis' added mass and drag",
    **{f"log_{what}_{d}": f"natural log of the factor on the {d} {name}"
       for what, name in (("drag", "quadratic drag"), ("added", "added mass")) for d in "uvwr"},
    "current_north": "north component of the water current (NED)",
    "current_east": "east component of the water current (NED)",
    **{f"gyro_bias_{a}": f"bias of the {a} rate gyro (body frame)" for a in "pqr"},
    "compass_bias": "bias of the compass (heading) measurement",
    "force_bias_w": "constant heave force the model lacks (weight minus buoyancy), body frame",
    "force_bias_p": "constant roll moment the model lacks (CG offset), body frame",
    "force_bias_q": "constant pitch moment the model lacks (CG offset), body frame",
}



class AdaptiveEKF:
    """x, P and one step: ``step(forces, measurement, rows(fuse), h)``."""

    def __init__(self, config: AdaptiveConfig, nominal: VehicleParameters,
                 noise_std: np.ndarray, dvl_std: float, initial_state: np.ndarray,
                 initial_std: np.ndarray) -> None:
        self.config = c = config
        self.thrust_max = float(nominal.thrust_max)
        self.allocation = allocation_matrix(nominal)
        self.rigid = np.array([nominal.mass] * 3 + list(nominal.inertia), float)
        self.added = np.asarray(nominal.added_mass, float)
        self.drag = np.asarray(nominal.drag, float)
        names = list(STATE_NAMES)
        n_scale = len(c.scales)
        self.drag_map = np.zeros((6, n_scale))
        self.added_map = np.zeros((6, n_scale))
        for k, (name, what, dofs) in enumerate(c.scales):
            for d in dofs:
                if what in ("both", "drag"):
                    self.drag_map[DOF.index(d), k] = 1.0
                if what in ("both", "added"):
                    self.added_map[DOF.index(d), k] = 1.0
            names.append(name)
        names += ["current_north", "current_east"] if c.estimate_current else []
        names += [f"gyro_bias_{a}" for a in "pqr"] if c.estimate_gyro_bias else []
        names += ["compass_bias"] if c.estimate_compass_bias else []
        names += [f"force_bias_{d}" for d in c.force_bias_dofs]
        names += [f"disturbance_{d}" for d in c.disturbance_dofs]
        self.names = tuple(names)
        self.n = n = len(names)
        index = {name: i for i, name in enumerate(names)}
        self.index = index
        self.i_current = index.get("current_north", -1)
        forces = [(d, f"force_bias_{d}", 0.0) for d in c.force_bias_dofs]
        forces += [(d, f"disturbance_{d}", 1.0 / c.disturbance_time) for d in c.disturbance_dofs]
        self.force_dof = np.array([DOF.index(d) for d, _, _ in forces], np.int64)
        self.force_state = np.array([index[name] for _, name, _ in forces], np.int64)
        self.force_decay = np.array([decay for _, _, decay in forces], float)
        self.coriolis = int(c.coriolis)
        # initial estimate and covariance
        self.x = np.zeros(n)
        self.x[:12] = initial_state
        std = np.zeros(n)
        std[:12] = initial_std
        std[12:12 + n_scale] = np.broadcast_to(np.asarray(c.scale_std, float), (n_scale,))
        q = np.zeros(n)
        q[:6] = c.process_noise
        for name, prior, walk in (("current", c.current_std, c.current_walk),
                                  ("gyro_bias", c.gyro_bias_std, c.gyro_bias_walk ** 2),
                                  ("compass_bias", c.compass_bias_std, c.compass_bias_walk ** 2),
                                  ("force_bias", c.force_bias_std, c.force_bias_walk ** 2)):
            for i, state in enumerate(names):
                if state.startswith(name):
                    std[i], q[i] = prior, walk
        for d in c.disturbance_dofs:          # Gauss-Markov: stationary sigma; white density 2 sigma^2 / T
            sigma = c.disturbance_std[DOF.index(d)]
            std[index[f"disturbance_{d}"]] = sigma
            q[index[f"disturbance_{d}"]] = 2.0 * sigma * sigma / c.disturbance_time
        self.P = np.diag(std ** 2)
        self.q_diagonal = q
        # measurement rows: state, bias (or -1), variance, wrap
        self.row_state = np.array(ROW_STATE, np.int64)
        bias = [-1] * 11
        if c.estimate_gyro_bias:
            for k, a in enumerate("pqr"):
                bias[1 + k] = index[f"gyro_bias_{a}"]
        if c.estimate_compass_bias:
            bias[7] = index["compass_bias"]
        self.row_bias = np.array(bias, np.int64)
        self.row_variance = np.concatenate([np.asarray(noise_std, float) ** 2, np.full(3, dvl_std ** 2)])
        self.row_wrap = np.array(ROW_WRAPS, np.int64)
        self.gain_mask = np.ones(n)
        for name in c.consider_states:
            if name in index:
                self.gain_mask[index[name]] = 0.0
        self.thrust = np.zeros(6)          # state of the nominal thruster lag
        self.nis, self.nis_dim = 0.0, 0
        #: Where each published augmented state is in x (-1: this preset has none).
        self.outputs_index = np.array([index.get(name, -1) for name in AUGMENTED_UNITS], np.int64)
        present = self.outputs_index >= 0
        self._present = present.astype(float)
        self._take = np.where(present, self.outputs_index, 0)
        self._patterns: dict[bytes, tuple] = {}
        self._setup_consider(index, n_scale)
        #: predict's arguments after x, P, forces, thrust and h: the model, fixed at set-up.
        self._predict_model = (*self.model(), int(c.statistical_drag), self.allocation, self.thrust_max, c.thruster_time_constant,
                               self.q_diagonal, c.thrust_uncertainty, c.thrust_error_time)
        self.outputs = self.current_outputs()

    def _setup_consider(self, index: dict, n_scale: int) -> None:
        """Consider analysis (Bierman 1977, "Factorization Methods for Discrete Sequential
        Estimation", ch. VIII): the filter assumes the considered drag log scales theta_c
        are 0; if they are not, its error e = x_hat - x grows as S theta_c with
        S' = A S - df/dtheta_c (predict) and S+ = (I - K H) S (update, the filter's own K),
        S(0) = 0, so the error covariance it publishes is P + S Sigma_c S'.  The kernel
        carries S (``predict``, ``update``; n x 0 without consider parameters)."""
        c = self.config
        k = len(c.consider_drag)
        self.n_consider = k
        self.consider_dof = np.array([DOF.index(d) for d in c.consider_drag], np.int64)
        self.sensitivity = np.zeros((self.n, k))
        self.consider_covariance = np.eye(k) * c.consider_drag_std ** 2

    def reported_covariance(self) -> np.ndarray:
        """The published error covariance: P, plus S Sigma_c S' with consider parameters."""
        if not self.n_consider:
            return self.P
        s = self.sensitivity
        covariance = self.P + s @ self.consider_covariance @ s.T
        return 0.5 * (covariance + covariance.T)      # the product's round-off is not symmetric

    def model(self) -> tuple:
        """The model arguments of the kernel's derivative and jacobian."""
        return (self.rigid, self.added, self.drag, self.drag_map, self.added_map, self.i_current,
                self.force_dof, self.force_state, self.force_decay, self.coriolis)

    def motor_curve(self, forces: np.ndarray) -> np.ndarray:
        """The thrust each motor gives for its command by the preset's static curve: a reverse
        command, saturated at thrust_max as the motors saturate it (paper eq 15), gives
        ``reverse_thrust_ratio`` of it; a forward one is the command (the kernel saturates it)."""
        ratio = self.config.reverse_thrust_ratio
        if ratio == 1.0:
            return forces
        reverse = np.maximum(forces, -self.thrust_max)
        return np.where(reverse < 0.0, ratio * reverse, forces)

    def process_noise(self, forces: np.ndarray) -> np.ndarray:
        """G Q G' for the commanded forces (the kernel part's thrust_and_noise, for tests)."""
        c = self.config
        return thrust_and_noise(
            self.motor_curve(np.asarray(forces, float)), self.thrust, 0.01, self.allocation, self.thrust_max,
            c.thruster_time_constant, self.x, self.rigid, self.added, self.added_map, self.q_diagonal,
            c.thrust_uncertainty, c.thrust_error_time)[2]

    def rows(self, fuse: np.ndarray) -> tuple:
        """The measurement rows whose ``fuse`` is true, with their states, biases, variances
        and wraps: ``step``'s selection.  A few masks recur (the sensor rates), so each is
        indexed once."""
        mask = np.asarray(fuse, dtype=bool)
        pattern = mask.tobytes()
        picked = self._patterns.get(pattern)
        if picked is None:
            rows = np.flatnonzero(mask)
            picked = self._patterns[pattern] = (rows, self.row_state[rows], self.row_bias[rows],
                                                self.row_variance[rows], self.row_wrap[rows])
        return picked

    def step(self, forces: np.ndarray, measurement: np.ndarray, rows: tuple, h: float) -> None:
        """Predict over the step with the commanded forces, then fuse the ``rows`` (from
        :meth:`rows`) of the 11-vector ``measurement``, and publish: one kernel call
        (``step``: ``predict``, ``update`` if a row is fused, ``outputs``).  Both vectors
        must be contiguous float64 (slices of one array are)."""
        try:
            self.x, self.P, self.thrust, self.sensitivity, self.nis, self.outputs = adaptive_flow_kernel.step(
                self.x, self.P, self.motor_curve(forces), self.thrust, h, *self._predict_model, self.sensitivity,
                self.consider_dof, measurement, *rows, self.gain_mask, self.consider_covariance, self._take,
                self._present)
        except ArithmeticError as error:
            raise singular_pitch(error) from None
        self.nis_dim = len(rows[0])

    def predict(self, forces: np.ndarray, h: float) -> None:
        """The first half of :meth:`step`: predict over the step with the commanded forces
        (the kernel's ``predict``); :meth:`correct` follows."""
        try:
            self.x, self.P, self.thrust, self.sensitivity = adaptive_flow_kernel.predict(
                self.x, self.P, self.motor_curve(forces), self.thrust, h, *self._predict_model, self.sensitivity,
                self.consider_dof)
        except ArithmeticError as error:
            raise singular_pitch(error) from None

    def correct(self, measurement: np.ndarray, rows: tuple) -> None:
        """The second half of :meth:`step`: fuse the ``rows`` of ``measurement`` (the
        kernel's ``update``, if a row is fused) and publish (``outputs``); the same
        arithmetic as the kernel's ``step`` after its ``predict``."""
        picked = rows[0]
        nis = 0.0
        if picked.shape[0] > 0:
            z = np.ascontiguousarray(np.asarray(measurement, dtype=float)[picked])
            self.x, self.P, nis, self.sensitivity = adaptive_flow_kernel.update(
                self.x, self.P, z, *rows[1:], self.gain_mask, self.sensitivity)
        self.nis, self.nis_dim = nis, len(picked)
        self.outputs = adaptive_flow_kernel.outputs(self.x, self.P, self.sensitivity, self.consider_covariance,
                                                    self._take, self._present, nis)

    def sigma(self) -> np.ndarray:
        return np.sqrt(np.diag(self.reported_covariance()))

    def current_outputs(self) -> np.ndarray:
        """The published vector (the kernel's ``outputs``): x_1..12, the variances 1..12,
        the 66 correlations of the vehicle states (i < j), the augmented values and sigmas
        (0 where absent), NIS; of the reported covariance."""
        return adaptive_flow_kernel.outputs(self.x, self.P, self.sensitivity, self.consider_covariance,
                                            self._take, self._present, self.nis)

"""The Subjugator vehicle model: constants, eqs 8-15, and the dynamics of eq 9.

Everything the paper gives (mass, size, radii of gyration, thrust limit) is
taken from section IV.A.  Everything it does not give (water density, added
mass, drag) is chosen here, once, with its unit and reason; every FMU reads
its defaults from :data:`NOMINAL`, the physical vehicle.  The paper's radii as
printed give a vehicle that cannot exist (vehicle_constraints.py); they are kept,
as :data:`PAPER_PRINTED`, for the paper's own system file only.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
import math
from typing import NamedTuple

import numpy as np

from .kinematics import rigid_body_kernel, singular_pitch

INCH = 0.0254          # m
POUND_MASS = 0.45359237  # kg

#: Density of the fresh water of a test pool, kg/m^3 (AUVSI RoboSub is held in one).
RHO_WATER = 1000.0

#: Paper, IV.A: 150 lb and 53.37 x 29.1 x 27.45 in (L x W x H).
MASS = 150.0 * POUND_MASS
LENGTH = 53.37 * INCH
WIDTH = 29.1 * INCH
HEIGHT = 27.45 * INCH
#: Paper, IV.A, as printed: "The radius of gyration for x, y, and z are 24.6402, 9.7861,
#: and 23.9856 in".  Not physical: 24.64 in about x exceeds 20.0 in, the largest distance
#: of any point of the 29.1 x 27.45 in cross-section from the x axis (its corner).
PAPER_GYRATION = np.array([24.6402, 9.7861, 23.9856]) * INCH
#: Radii of gyration about body x, y, z, m: the paper's with x and y exchanged (9.7861,
#: 24.6402, 23.9856 in).  Why the exchange: for a body 53 in long and 28-29 in across, the
#: radius about the long (x) axis is the smallest and those about the two transverse axes
#: nearly equal (a uniform box of these sides: 11.6, 17.3, 17.5 in); the printed y value is
#: the smallest and x and z nearly equal, the pattern of a body long in y.  Exchanged, each
#: radius is inside its bound (20.0, 30.0, 30.4 in) and the moments obey the triangle
#: inequality (vehicle_constraints.py, tests/unit/test_vehicle_constraints.py).
GYRATION = PAPER_GYRATION[[1, 0, 2]]
#: Paper, IV.B: each motor is limited to 107 N (24 lbf).
THRUST_MAX = 107.0

#: Drag coefficients (dimensionless), not given by the paper.  Subjugator is a
#: bluff, box-like frame: 0.8 along its rounded bow, 1.0 broadside and
#: vertically, the flat-plate value (Hoerner, Fluid-Dynamic Drag, 1965, ch. 3).
DRAG_COEFFICIENT = np.array([0.8, 1.0, 1.0, 1.0, 1.0, 1.0])

STATE_NAMES = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "roll", "pitch", "yaw")
STATE_UNITS = ("m/s",) * 3 + ("rad/s",) * 3 + ("m",) * 3 + ("rad",) * 3
STATE_MEANINGS = (
    "surge velocity (body x)", "sway velocity (body y)", "heave velocity (body z, down)",
    "roll rate (body x)", "pitch rate (body y)", "yaw rate (body z)",
    "north position (NED)", "east position (NED)", "depth (NED z, down)",
    "roll angle phi", "pitch angle theta", "yaw angle psi (heading)",
)
DOF = ("u", "v", "w", "p", "q", "r")
#: eq 15: left, right, top, bottom, front, back motors.
MOTOR_NAMES = ("f_xL", "f_xR", "f_yT", "f_yB", "f_zF", "f_zB")
MOTOR_MEANINGS = ("left surge motor", "right surge motor", "top sway motor",
                  "bottom sway motor", "front heave motor", "back heave motor")


def _prolate_spheroid_k_factors(length: float, diameter: float) -> tuple[float, float, float]:
    """Lamb's added-mass k-factors of a prolate spheroid (Fossen 2011, Handbook
    of Marine Craft Hydrodynamics and Motion Control, section 6.4.1):
    k1 axial, k2 transverse, k' rotational about a transverse axis."""
    e = math.sqrt(1.0 - (diameter / length) ** 2)
    log_term = math.log((1.0 + e) / (1.0 - e))
    alpha0 = 2.0 * (1.0 - e ** 2) / e ** 3 * (0.5 * log_term - e)
    beta0 = 1.0 / e ** 2 - (1.0 - e ** 2) / (2.0 * e ** 3) * log_term
    k1 = alpha0 / (2.0 - alpha0)
    k2 = beta0 / (2.0 - beta0)
    k_rot = e ** 4 * (beta0 - alpha0) / (
        (2.0 - e ** 2) * (2.0 * e ** 2 - (2.0 - e ** 2) * (beta0 - alpha0)))
    return k1, k2, k_rot


@dataclass(frozen=True)
class VehicleParameters:
    """One vehicle: rigid body, hydrodynamics (eq 8) and thruster geometry (eq 14)."""

    mass: float                 # kg, rigid-body mass m
    inertia: tuple[float, float, float]      # kg m^2, Ix Iy Iz
    added_mass: tuple[float, ...]            # kg (u v w), kg m^2 (p q r): C_m rho A of eq 8
    drag: tuple[float, ...]                  # kg/m (u v w), kg m^2 (p q r): C_d rho D / 2 of eq 8
    length: float               # m, L of eq 14 (pitch lever arm is L/2)
    width: float                # m, w of eq 14 (roll and yaw lever arms are w/2)
    thrust_max: float           # N, saturation of each motor

    def scaled(self, hydro_scale: float) -> "VehicleParameters":
        """The same vehicle with added mass and drag multiplied by hydro_scale
        (the scaling factor of the paper's Figures 8-9)."""
        return replace(self,
                       added_mass=tuple(hydro_scale * a for a in self.added_mass),
                       drag=tuple(hydro_scale * d for d in self.drag))


def vehicle_with_gyration(gyration: np.ndarray) -> VehicleParameters:
    """The vehicle of IV.A with radii of gyration ``gyration`` (m, about body x y z): I = m k^2,
    and the added mass and drag chosen below from the hull."""
    inertia = tuple(float(i) for i in MASS * np.asarray(gyration) ** 2)
    # Added mass: an equivalent prolate spheroid of the vehicle's length and of
    # the diameter of its mean cross-section, scaled to the displaced mass,
    # which equals MASS for a neutrally buoyant vehicle.  Roll has no added
    # inertia for a true spheroid; the frame does, so roll takes k' as well.
    k1, k2, k_rot = _prolate_spheroid_k_factors(LENGTH, math.sqrt(WIDTH * HEIGHT))
    added_mass = (k1 * MASS, k2 * MASS, k2 * MASS,
                  k_rot * inertia[0], k_rot * inertia[1], k_rot * inertia[2])
    # Quadratic drag of eq 8, d = C_d rho A / 2, with A the projected area
    # normal to each axis.  Rotation: strip theory of a flat plate of span b
    # and height h turning about its middle, d = C_d rho h b^4 / 64.
    area = (WIDTH * HEIGHT, LENGTH * HEIGHT, LENGTH * WIDTH)
    plate = (LENGTH * WIDTH ** 4, WIDTH * LENGTH ** 4, HEIGHT * LENGTH ** 4)  # (h b^4) roll, pitch, yaw
    cd = DRAG_COEFFICIENT
    drag = tuple(float(d) for d in [0.5 * RHO_WATER * cd[i] * area[i] for i in range(3)]
                 + [RHO_WATER * cd[3 + i] * plate[i] / 64.0 for i in range(3)])
    return VehicleParameters(mass=MASS, inertia=inertia, added_mass=added_mass,
                             drag=drag, length=LENGTH, width=WIDTH, thrust_max=THRUST_MAX)


#: The nominal model: the one the controller and the estimator believe in,
#: and the plant's truth when hydro_scale = 1; the physical radii :data:`GYRATION`.
NOMINAL = vehicle_with_gyration(GYRATION)
#: The vehicle with the radii as the paper prints them (:data:`PAPER_GYRATION`), not
#: physical: systems/paper.ssd binds it, so that the paper's run is reproduced to the bit.
PAPER_PRINTED = vehicle_with_gyration(PAPER_GYRATION)


def mass_matrix_diagonal(params: VehicleParameters) -> np.ndarray:
    """Diagonal of M, eq 10: rigid-body mass and inertia plus added mass (eq 8)."""
    rigid = np.array([params.mass] * 3 + list(params.inertia))
    return rigid + np.asarray(params.added_mass)


def allocation_matrix(params: VehicleParameters) -> np.ndarray:
    """B of eq 14: tau = B f, with f ordered as in eq 15."""
    half_w, half_l = params.width / 2.0, params.length / 2.0
    return np.array([
        [1.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, -1.0, -1.0],
        [0.0, 0.0, half_w, -half_w, 0.0, 0.0],
        [0.0, 0.0, 0.0, 0.0, half_l, -half_l],
        [half_w, -half_w, 0.0, 0.0, 0.0, 0.0],
    ])


def saturate(forces: np.ndarray, limit: float) -> np.ndarray:
    """Each motor clipped to +-limit (IV.B: 107 N).  (np.clip does the same at
    twice the cost on a 6-vector; NaN passes through either way.)"""
    return np.minimum(np.maximum(forces, -limit), limit)


class VehicleDynamics:
    """The 12-state model of eqs 1-15 with its constants as arrays, for the
    kernel fmus/common/rigid_body_kernel.py, where the equations are written.

    State X = [u v w p q r  x y z phi theta psi] (eq 2, eq 6).  The water
    current is constant in the NED frame; it enters through the relative
    velocity of Morison's equation (eq 7).
    """

    def __init__(self, params: VehicleParameters,
                 current_ned: np.ndarray | None = None) -> None:
        self.params = params
        self.mass_diagonal = mass_matrix_diagonal(params)
        self.inverse_mass = 1.0 / self.mass_diagonal
        self.added_mass = np.asarray(params.added_mass, dtype=float)
        self.drag = np.asarray(params.drag, dtype=float)
        self.allocation = allocation_matrix(params)
        self.allocation_inverse = np.linalg.inv(self.allocation)
        self.current_ned = np.zeros(3) if current_ned is None else np.array(current_ned, float)
        self._constants = (self.drag, self.inverse_mass, self.added_mass, self.current_ned)

    def body_acceleration(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """nu_dot from eq 9, M nu_dot + C(nu_r) nu_r = tau, with nu_r the relative velocity
        (eq 7); see rigid_body_kernel.body_acceleration."""
        return rigid_body_kernel.body_acceleration(np.ascontiguousarray(state, float),
                                            np.ascontiguousarray(tau, float), *self._constants)

    def derivative(self, state: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """X_dot = [nu_dot ; eta_dot] (eqs 3 and 9)."""
        try:
            return rigid_body_kernel.state_derivative(np.ascontiguousarray(state, float),
                                               np.ascontiguousarray(tau, float), *self._constants)
        except ArithmeticError as error:
            raise singular_pitch(error) from None

    def rk4(self, state: np.ndarray, tau: np.ndarray, dt: float, steps: int) -> np.ndarray:
        """``steps`` RK4 steps of size dt of eqs 3 and 9, tau held over them."""
        try:
            return rigid_body_kernel.rk4_steps(state, tau, dt, steps, *self._constants)
        except ArithmeticError as error:
            raise singular_pitch(error) from None

    def thrust_to_tau(self, forces: np.ndarray) -> np.ndarray:
        """Eq 12, tau = B f, each row summed in index order, as the kernels sum it (a matrix
        product goes to BLAS, whose kernel, and so its rounding, depends on the CPU)."""
        return (self.allocation * forces).sum(axis=1)

    def tau_to_thrust(self, tau: np.ndarray) -> np.ndarray:
        """B^-1 tau: the motor forces that produce tau (B is square and regular)."""
        return self.allocation_inverse @ tau


class ParameterRow(NamedTuple):
    """One vehicle parameter as an FMU variable."""

    name: str
    value: float
    unit: str
    meaning: str
    strictly_positive: bool    # zero is illegal too (a mass, a length); else zero is allowed (no drag)


def parameter_table() -> list[ParameterRow]:
    """The vehicle parameters as FMU variables, with their nominal values.

    One table serves every FMU that carries the model, so their names, units,
    defaults and legal ranges cannot drift apart.
    """
    p = NOMINAL
    rows = [ParameterRow("mass", p.mass, "kg", "rigid-body mass m (paper IV.A: 150 lb)", True)]
    for axis, value in zip("xyz", p.inertia):
        rows.append(ParameterRow(f"inertia_{axis}", value, "kg.m2",
                                 f"rigid-body moment of inertia about body {axis} (m k^2; k: paper IV.A's "
                                 "radii with x and y exchanged, docs/equations.md)", True))
    for dof, value in zip(DOF, p.added_mass):
        unit = "kg" if dof in "uvw" else "kg.m2"
        rows.append(ParameterRow(f"added_mass_{dof}", value, unit,
                                 f"added mass in {dof} (eq 8, C_m rho A)", False))
    for dof, value in zip(DOF, p.drag):
        unit = "kg/m" if dof in "uvw" else "kg.m2"
        rows.append(ParameterRow(f"drag_{dof}", value, unit,
                                 f"quadratic drag coefficient in {dof} (eq 8, C_d rho D / 2)", False))
    rows.append(ParameterRow("length", p.length, "m", "vehicle length L, pitch lever arm L/2 (eq 14)", True))
    rows.append(ParameterRow("width", p.width, "m", "vehicle width w, roll and yaw lever arms w/2 (eq 14)", True))
    rows.append(ParameterRow("thrust_max", p.thrust_max, "N", "saturation of each motor (paper IV.B: 107 N)", False))
    return rows


def parameter_values(params: VehicleParameters) -> dict[str, float]:
    """``params`` as FMU variable values, by the names of :func:`parameter_table`."""
    values = {"mass": params.mass, "length": params.length, "width": params.width,
              "thrust_max": params.thrust_max}
    values.update({f"inertia_{a}": v for a, v in zip("xyz", params.inertia)})
    values.update({f"added_mass_{d}": v for d, v in zip(DOF, params.added_mass)})
    values.update({f"drag_{d}": v for d, v in zip(DOF, params.drag)})
    return values


def parameters_from_values(values: dict[str, float]) -> VehicleParameters:
    """Inverse of :func:`parameter_table`: build the parameters from FMU variable values."""
    return VehicleParameters(
        mass=values["mass"],
        inertia=tuple(values[f"inertia_{a}"] for a in "xyz"),
        added_mass=tuple(values[f"added_mass_{d}"] for d in DOF),
        drag=tuple(values[f"drag_{d}"] for d in DOF),
        length=values["length"], width=values["width"], thrust_max=values["thrust_max"])



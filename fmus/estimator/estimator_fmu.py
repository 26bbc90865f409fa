"""The estimator role as FMI variables, and the base of the FMUs that run a filter.

Every estimator (the paper's EKF, the adaptive EKF, a third party's) takes the eight
measurements of eq 35 and the six motor forces and returns the estimated state and the
diagonal of its error covariance P (docs/interfaces.md), so that one can replace
another by changing only the component's source in the system file.
:class:`EstimatorPorts` declares those variables, in the contract's order, for every
estimator FMU; a DVL-aided estimator that fuses only new samples also has the DVL's
velocity and validity and the plant's sample counters, where the contract puts them, and
one without a DVL that fuses only new samples (the paper's EKF) the sensor groups' counters.
:class:`EstimatorFmu` is what the estimator FMUs share: the ports, the parameters every
filter has (the assumed sensor noise, the initial estimate's standard deviation, the
nominal vehicle), and a filter built at initialisation whose outputs are published then
and at every step; each subclass declares its own parameters, builds its filter and
steps it.
"""
from __future__ import annotations

from abc import abstractmethod

from ..common.fmi_variables import Block, IntegerBlock
from ..common.fmi_slave import SubjugatorSlave
from ..common.measurement import (COUNTER_NAMES, DVL_NAMES, GROUP_NAMES, MEASURED_STATES, MEASUREMENT_NAMES,
                                  MEASUREMENT_UNITS, NOISE_STD)
from ..common.scenario import PAPER_EXPERIMENT
from ..common.vehicle import MOTOR_MEANINGS, MOTOR_NAMES, STATE_MEANINGS, STATE_NAMES, STATE_UNITS
from ..common.vehicle_parameters_fmu import declare_vehicle

#: Initial standard deviation of the estimate: the vehicle starts at rest at a
#: known point, so velocities to 0.01 m/s or rad/s, position to 0.1 m and
#: angles to 0.02 rad.
INITIAL_STD = (0.01,) * 6 + (0.1,) * 3 + (0.02,) * 3
#: The unit of each state's error variance.
VARIANCE_UNITS = {"m/s": "m2/s2", "rad/s": "rad2/s2", "m": "m2", "rad": "rad2"}


class EstimatorPorts:
    """The inputs and outputs of one estimator instance, declared in the contract's order.

    ``aided``: also the DVL's velocity over ground (fused with the measurements: it
    follows them in the store) and, after the forces, the DVL's validity flag and the
    sample counters of every sensor group; otherwise those are None.  ``counted``
    (without ``aided``): after the forces, the counters of the sensor groups but the DVL's.
    """

    def __init__(self, slave: SubjugatorSlave, aided: bool = False, counted: bool = False) -> None:
        self.measurements: Block = slave.declare(
            "input", MEASUREMENT_NAMES, [0.0] * len(MEASUREMENT_NAMES), MEASUREMENT_UNITS,
            [f"measured {STATE_MEANINGS[STATE_NAMES.index(n)]}" for n in MEASURED_STATES])
        self.dvl: Block | None = slave.declare(
            "input", DVL_NAMES, [0.0] * 3, "m/s",
            [f"DVL velocity over ground along body {a} (held between pings)" for a in "xyz"]) if aided else None
        self.forces: Block = slave.declare("input", MOTOR_NAMES, [0.0] * 6, "N",
                                           [f"force of the {m} (eq 15)" for m in MOTOR_MEANINGS])
        slave.declare_array_view("thrust", MOTOR_NAMES,
                                 "forces of the six thrusters (eq 15): " + ", ".join(MOTOR_NAMES))
        self.dvl_valid: IntegerBlock | None = None
        self.counts: IntegerBlock | None = None
        if aided:
            self.dvl_valid = slave.declare_integers(
                "input", ["dvl_valid"], [0], ["1 if the last DVL ping had bottom lock and arrived, else 0"],
                minimum=0, maximum=1)
        if aided or counted:
            groups = len(GROUP_NAMES) if aided else len(GROUP_NAMES) - 1      # the DVL's is last
            self.counts = slave.declare_integers(
                "input", COUNTER_NAMES[:groups], [-1] * groups,
                [f"{g} samples since initialisation (-1, unconnected: a new sample every step)"
                 for g in GROUP_NAMES[:groups]], minimum=-1)
        self.estimate: Block = slave.declare("output", STATE_NAMES, [None] * 12, STATE_UNITS,
                                             [f"estimated {m}" for m in STATE_MEANINGS])
        self.variance: Block = slave.declare(
            "output", [f"P_{n}" for n in STATE_NAMES], [None] * 12,
            [VARIANCE_UNITS[u] for u in STATE_UNITS],
            [f"error variance of the estimated {m} (diagonal of P)" for m in STATE_MEANINGS])
        slave.declare_array_view("estimate", STATE_NAMES, "the estimated state: " + ", ".join(
            f"{n} ({u})" for n, u in zip(STATE_NAMES, STATE_UNITS)))
        slave.declare_computed_array(
            "covariance", (12, 12), slave.covariance_values,
            "error covariance P of the estimate (eq 37), rows and columns in the estimate's order; "
            "its diagonal is P_u ... P_yaw", like=[f"P_{n}" for n in STATE_NAMES])
        # The Real inputs, and these outputs, are each one run of the store: read and written whole.
        self.inputs = slave.joined(*(b for b in (self.measurements, self.dvl, self.forces) if b is not None))
        self.outputs = slave.joined(self.estimate, self.variance)


class EstimatorFmu(SubjugatorSlave):
    """An estimator FMU: measurements and motor forces in, the estimate and its variances out."""

    component = "estimator"
    default_experiment = PAPER_EXPERIMENT
    #: Whether the filter is DVL-aided and told which samples are new (EstimatorPorts).
    aided = False
    #: Whether, without a DVL, it is told which sensor samples are new (EstimatorPorts).
    counted = False

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.ports = EstimatorPorts(self, self.aided, self.counted)    # first: the contract's variables

    def declare_noise_std(self) -> Block:
        """The assumed standard deviation of each measurement (R of eq 37), the plant's by default."""
        return self.declare(
            "parameter", [f"noise_std_{n}" for n in MEASURED_STATES],
            [NOISE_STD[n] for n in MEASURED_STATES], MEASUREMENT_UNITS,
            [f"assumed standard deviation of the {n} measurement (R of eq 37)"
             for n in MEASURED_STATES], minimum=0.0, exclusive=True)

    def declare_initial_state(self, meaning: str) -> Block:
        """``initial_<state>``, zero by default; ``meaning`` is its description with
        ``{state}`` for what the state is."""
        return self.declare("parameter", [f"initial_{n}" for n in STATE_NAMES], [0.0] * 12, STATE_UNITS,
                            [meaning.format(state=m) for m in STATE_MEANINGS])

    def declare_initial_std(self) -> Block:
        """The initial estimate's standard deviation of each state (P(0) = diag of its squares)."""
        return self.declare(
            "parameter", [f"initial_std_{n}" for n in STATE_NAMES], INITIAL_STD, STATE_UNITS,
            [f"initial standard deviation of the {m} estimate" for m in STATE_MEANINGS],
            minimum=0.0, exclusive=True)

    def declare_nominal_vehicle(self) -> Block:
        """The filter's model of the vehicle, the ``nominal_*`` parameters (vehicle_parameters_fmu.py)."""
        return declare_vehicle(self, "nominal")

    @abstractmethod
    def build_filter(self):
        """The filter, from the parameter values; raise ModelError if they are unusable."""

    def covariance_matrix(self):
        """The filter's error covariance as published (12 x 12): the diagonal of the
        ``P_*`` outputs; a filter that publishes another than its ``covariance`` says so."""
        return self.filter.covariance

    def covariance_values(self) -> list[float]:
        """The FMI 3.0 form's ``covariance`` array, row-major: zeros until initialisation
        builds the filter, as the ``P_*`` outputs are."""
        if not self._initialized:
            return [0.0] * 144
        return self.covariance_matrix().ravel().tolist()

    @abstractmethod
    def publish(self) -> None:
        """Write the filter's current outputs into the output variables."""

    def setup(self) -> None:
        self.filter = self.build_filter()
        self.publish()

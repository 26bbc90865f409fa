"""The FMI side shared by every Subjugator FMU, on top of pythonfmu's Fmi2Slave.

pythonfmu leaves three things to the model author that a conforming FMU
needs, and this base class supplies them once:

* a complete modelDescription (fmi_model_description.py): units and
  UnitDefinitions, explicit variability and initial, ModelStructure with
  Outputs *and* InitialUnknowns (pythonfmu writes none, which ``fmpy
  validate`` rejects), honest output dependencies (outputs are computed in
  doStep, so none depends directly on an input), and a DefaultExperiment;
* validation: parameters are checked once at initialisation and inputs at
  every step, and a bad value is reported through the FMI logger with the
  component, the variable and the value (a bare Python exception would
  reach the host only as "fmi2Fatal" with no text);
* fast, list-backed storage of the variables, read and written by the model
  as contiguous blocks and by the host without a Python call per variable
  (fmi_variables.py, the base of the class here).

This module is the FMU's lifecycle on those variables: initialisation (the
parameters checked, the model built, which kernels run compiled logged), the
step (the inputs checked, a refusal reported by name) and the FMU state.  It is
generic: it knows FMI and the kernel loader, not the vehicle.  An FMU that
carries the vehicle model declares its parameters through vehicle_parameters_fmu.py.
"""
from __future__ import annotations

import math
from abc import abstractmethod
from types import ModuleType
from xml.etree.ElementTree import Element

from pythonfmu.enums import Fmi2Status

from .compiled import backend, describe
from .fmi3_arrays import ArrayDeclarations
from .fmi_model_description import VariableSpec, add_vendor_tools, complete_model_description
from .fmi_variables import SlaveVariables


class ModelError(ValueError):
    """A value the model cannot work with; its text names the variable and value."""


class SubjugatorSlave(ArrayDeclarations, SlaveVariables):
    """Base of every Subjugator FMU: declare variables (SlaveVariables), then implement
    :meth:`setup` (after the parameters are known) and :meth:`step`."""

    author = "Subjugator FMI toolkit contributors"
    license = "MIT"
    version = "1.0.0"
    #: get/set FMU state restores everything (FMI variables + internal_state());
    #: a slave whose setup() has side effects beyond the process (sockets) sets False.
    supports_fmu_state = True
    #: Whether setup() computes the outputs' initial values from the inputs (a controller's
    #: law does), for the InitialUnknowns' dependencies; otherwise from the parameters alone.
    initial_outputs_use_inputs = False
    #: The kernel modules (fmus/common/compiled.py) the model computes with, for the log.
    kernels: tuple[ModuleType, ...] = ()
    #: Whether the model's step() hands every Real input to a kernel that refuses a
    #: non-finite one with ValueError (rigid_body_kernel.finite_length).  do_step then
    #: leaves the check to the kernel, which makes it in nanoseconds where the check in
    #: Python takes 0.4-1 us a step, and reports the refusal as the error naming the
    #: input (:meth:`_named`).  Integer bounds are checked here all the same.  A model
    #: may set it per instance in setup() (the plant does: its effects' path does not).
    kernel_checks_real_inputs = False

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self._initialized = False        # True once setup() has built the model
        self._checks_inputs = True       # whether do_step checks the inputs (_plan_input_checks)

    # ---------------------------------------------------------------- lifecycle
    def exit_initialization_mode(self) -> None:
        try:
            self._validate_parameters()
            self.setup()
        except Exception as error:  # reported, then fatal: the instance is unusable
            self._report(self._named(error))
            raise
        self._plan_input_checks()
        self._initialized = True
        self._log_kernels()

    def _log_kernels(self) -> None:
        """Say which kernels run compiled: a fallback to the Python source is a
        warning (the results are the same, the run several times slower)."""
        compiled = [describe(k) for k in self.kernels if backend(k) == "pythran"]
        if compiled:
            self.log(f"{self.component}: compiled kernels: {', '.join(compiled)}")
        for kernel in self.kernels:
            if backend(kernel) != "pythran":
                self.log(f"{self.component}: {describe(kernel)}: the model runs on the Python source, "
                         "correct but slower", Fmi2Status.warning)

    def do_step(self, current_time: float, step_size: float) -> bool:
        try:
            if not step_size > 0.0 or not math.isfinite(step_size):
                raise ModelError(f"communication step size = {step_size!r} must be positive")
            if self._checks_inputs:
                self._validate_inputs(current_time)
            self.step(current_time, step_size)
        except Exception as error:   # the step is refused (fmi2Discard), with the reason logged
            self._report(self._named(error), current_time)
            return False
        return True

    def setup(self) -> None:
        """Build the model from the parameter values; raise ModelError if they are unusable."""

    # ---------------------------------------------------------------- FMU state
    def internal_state(self) -> dict:
        """What the model keeps besides its FMI variables (integrator state, RNG,
        covariance), JSON-ready: numpy arrays as lists.  Everything that setup()
        derives from the parameters is left out; it is rebuilt on restore."""
        return {}

    def restore_internal_state(self, state: dict) -> None:
        """Inverse of :meth:`internal_state`, called after setup() on restore."""

    def _get_fmu_state(self) -> dict:
        if not self.supports_fmu_state:
            error = ModelError("fmi2GetFMUstate is not supported (canGetAndSetFMUstate=false)")
            self._report(error)
            raise error
        # pythonfmu keeps the returned object itself as the fmi2FMUstate and
        # serialises it with json: fresh lists and plain numbers only.
        return {"real": list(self._real),
                "integer": {name: int(getattr(self, name)) for name in self._integer_minimum},
                "integer_store": list(self._integer),
                "string": {name: str(getattr(self, name)) for name in self._strings},
                "initialized": self._initialized,
                "internal": self.internal_state() if self._initialized else {}}

    def _set_fmu_state(self, state: dict) -> None:
        try:
            if not self.supports_fmu_state:
                raise ModelError("fmi2SetFMUstate is not supported (canGetAndSetFMUstate=false)")
            real = [float(v) for v in state["real"]]
            if len(real) != len(self._real):
                raise ModelError(f"FMU state has {len(real)} Real values, this model {len(self._real)}")
            integers = [int(v) for v in state.get("integer_store", [])]
            if len(integers) != len(self._integer):
                raise ModelError(f"FMU state has {len(integers)} Integer values, this model {len(self._integer)}")
            self._real[:] = real                  # in place: the blocks share this list
            self._integer[:] = integers
            for name, value in state["integer"].items():
                setattr(self, name, int(value))
            for name, value in state.get("string", {}).items():
                setattr(self, name, str(value))
            if state["initialized"]:
                self.setup()                      # the derived model, from the restored parameters
                self._plan_input_checks()
                self.restore_internal_state(state["internal"])
                self._real[:] = real              # setup() published outputs: put the saved ones back
                self._integer[:] = integers
            self._initialized = bool(state["initialized"])
        except Exception as error:
            self._report(error)
            raise

    @abstractmethod
    def step(self, current_time: float, step_size: float) -> None:
        """Advance from current_time to current_time + step_size and set the outputs."""

    # --------------------------------------------------------------- validation
    def _validate_parameters(self) -> None:
        for block in self._parameters:
            for name, value in block.as_dict().items():
                spec = self._spec(name)
                if not math.isfinite(value):
                    raise ModelError(f"parameter {name} = {value!r} is not finite")
                if spec.minimum is not None:
                    too_small = value <= spec.minimum if spec.exclusive else value < spec.minimum
                    if too_small:
                        relation = ">" if spec.exclusive else ">="
                        raise ModelError(f"parameter {name} = {value!r} must be {relation} {spec.minimum:g}")
                if spec.maximum is not None and value > spec.maximum:
                    raise ModelError(f"parameter {name} = {value!r} must be <= {spec.maximum:g}")
        for name, minimum in self._integer_minimum.items():
            if getattr(self, name) < minimum:
                raise ModelError(f"parameter {name} = {getattr(self, name)!r} must be >= {minimum}")

    def _plan_input_checks(self) -> None:
        """Whether do_step checks the inputs: not when there are none, nor when the
        model's kernel checks the Reals and there is no Integer bound."""
        reals = bool(self._input_runs) and not self.kernel_checks_real_inputs
        self._checks_inputs = reals or bool(self._integer_bounds)

    def _validate_inputs(self, current_time: float) -> None:
        # One sum per run of adjacent input blocks: it is finite when every value is
        # (a NaN or an infinity propagates); only a sum that is not, which finite values
        # can also give by overflowing, is searched value by value.
        store = self._real
        for start, stop in self._input_runs:
            if not math.isfinite(sum(store[start:stop])):
                self._refuse_non_finite_input()
        store_i = self._integer
        for start, stop, names, low, high in self._integer_bounds:   # a block's extremes, then which
            values = store_i[start:stop]
            if (low is not None and min(values) < low) or (high is not None and max(values) > high):
                name, value = next((n, v) for n, v in zip(names, values)
                                   if (low is not None and v < low) or (high is not None and v > high))
                raise ModelError(f"input {name} = {value!r} is outside "
                                 f"[{'' if low is None else low}, {'' if high is None else high}]")

    def _named(self, error: Exception) -> Exception:
        """The error to report: a kernel's refusal of the inputs (a ValueError, with
        kernel_checks_real_inputs) as the ModelError naming the first non-finite one."""
        if (self.kernel_checks_real_inputs and isinstance(error, ValueError)
                and not isinstance(error, ModelError)):
            try:
                self._refuse_non_finite_input()
            except ModelError as named:
                return named
        return error

    def _refuse_non_finite_input(self) -> None:
        """Raise the ModelError naming the first non-finite input, if there is one."""
        for block in self._inputs:
            for name, value in zip(block.names, self._real[block.start:block.stop]):
                if not math.isfinite(value):
                    raise ModelError(f"input {name} = {value!r} is not finite")

    def _spec(self, name: str) -> VariableSpec:
        return next(s for s in self.specs if s.name == name)

    def _report(self, error: Exception, time: float | None = None) -> None:
        when = "" if time is None else f" at t = {time:.6g} s"
        kind = "" if isinstance(error, ModelError) else f"{type(error).__name__}: "
        self.log(f"{self.component}{when}: {kind}{error}", Fmi2Status.error)

    # -------------------------------------------------------- modelDescription
    def to_xml(self, model_options: dict[str, str] = dict()) -> Element:
        root = complete_model_description(super().to_xml(model_options), self.specs + self.integer_specs,
                                          [v.causality for v in self.vars.values()],
                                          self.supports_fmu_state, self.initial_outputs_use_inputs)
        return add_vendor_tools(root, [tool for tool in self.fmi3_annotations() if tool is not None])

    def fmi3_annotations(self) -> list[Element | None]:
        """What the FMI 3.0 form adds (fmi3_model_description.py reads it): its arrays,
        and a clocked slave's clock (clocked_slave.py)."""
        return [self.array_annotation()]

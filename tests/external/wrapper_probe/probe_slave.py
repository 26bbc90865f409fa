"""A plain pythonfmu slave (no project code, no numpy) that exercises the FMI wrapper
(tests/external/test_native_wrapper.py builds it with pythonfmu's FmuBuilder).

Variables (value references in registration order):
  0 x      Real input          4 n     Integer parameter
  1 y      Real output (= 2 x) 5 flag  Boolean parameter
  2 mode   Integer parameter   6 label String parameter
  3 gain   Real parameter
mode: 0 normal; 1 do_step raises RuntimeError; 2 do_step returns False
without logging; 3 exit_initialization_mode raises; 4 do_step logs messages
(one with a '%' in it) at several statuses; 5 get_real returns the wrong length;
6 get_real keeps every list of value references it is given (self.kept);
7 get_real changes the list it is given (appends to it) before it returns;
8 every getter returns values of other types that convert (an int for a Real,
True for an Integer, a list for a Boolean, an int for a String); 9 every getter
returns values that do not convert (a str for a Real and an Integer, an object
without a truth value, an object whose str() raises); 10 get_integer returns
2**40, which no fmi2Integer holds.
set_real raises ValueError for x > 1e6 (a value the model cannot take).
"""
from pythonfmu import Boolean, Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real, String
from pythonfmu.enums import Fmi2Status


class NoTruthValue:
    def __bool__(self):
        raise TypeError("a NoTruthValue is neither true nor false")


class Unprintable:
    def __str__(self):
        raise ValueError("an Unprintable cannot be shown")


class WrapperProbe(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.kwargs_seen = sorted(kwargs)
        self.x = 0.0
        self.y = 0.0
        self.mode = 0
        self.gain = 2.0
        self.n = 7
        self.flag = True
        self.label = "probe"
        self.steps = 0
        self.kept = []
        self.register_variable(Real("x", causality=Fmi2Causality.input, variability=Fmi2Variability.continuous))
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))
        self.register_variable(Integer("mode", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Real("gain", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Integer("n", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(Boolean("flag", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.register_variable(String("label", causality=Fmi2Causality.parameter, variability=Fmi2Variability.tunable))
        self.log(f"constructed with {','.join(self.kwargs_seen)} visible={self.visible!r} "
                 f"resources={self.resources}")

    def set_real(self, vrs, values):
        for vr, value in zip(vrs, values):
            if vr == 0 and value > 1e6:
                raise ValueError(f"x = {value!r} is out of range")
        super().set_real(vrs, values)

    def get_real(self, vrs):
        values = super().get_real(vrs)
        if self.mode == 6:
            self.kept.append((vrs, list(vrs)))
        if self.mode == 7:
            vrs.append(99)
        if self.mode == 8:
            return [3 for _ in values]
        if self.mode == 9:
            return ["abc" for _ in values]
        return values + [0.0] if self.mode == 5 else values

    def get_integer(self, vrs):
        values = super().get_integer(vrs)
        if self.mode == 8:
            return [True for _ in values]
        if self.mode == 9:
            return ["abc" for _ in values]
        return [2 ** 40 for _ in values] if self.mode == 10 else values

    def get_boolean(self, vrs):
        values = super().get_boolean(vrs)
        if self.mode == 8:
            return [[1] for _ in values]
        return [NoTruthValue() for _ in values] if self.mode == 9 else values

    def get_string(self, vrs):
        values = super().get_string(vrs)
        if self.mode == 8:
            return [42 for _ in values]
        return [Unprintable() for _ in values] if self.mode == 9 else values

    def exit_initialization_mode(self):
        if self.mode == 3:
            self.log("probe: refusing to initialise", Fmi2Status.error)
            raise ArithmeticError("mode 3 refuses initialisation")

    def do_step(self, current_time, step_size):
        if self.mode == 1:
            raise RuntimeError(f"mode 1 raises at t = {current_time}")
        if self.mode == 2:
            return False
        if self.mode == 4:
            self.log("probe: ok message 100% sure")
            self.log("probe: a warning", Fmi2Status.warning)
            self.log("probe: custom category", category="logAll")
            self.log("probe: an error message", Fmi2Status.error)
        self.steps += 1
        self.y = self.gain * self.x
        return True

"""The smallest pythonfmu slave that needs numpy: its module imports it at the top, as
our FMUs' modules do.  tests/external/test_native_wrapper.py builds it with pythonfmu's
FmuBuilder alone, so that pythonfmu's own binary can be compared with our wrapper
where numpy cannot be imported."""
import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class NumpyProbe(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.register_variable(Real("y", causality=Fmi2Causality.output, variability=Fmi2Variability.continuous))

    def do_step(self, current_time, step_size):
        self.y = float(np.sin(current_time))
        return True

"""The paper's scenario (IV.B), the defaults of every FMU's DefaultExperiment."""
from pythonfmu.default_experiment import DefaultExperiment

#: Circle of 12 m diameter centred on the origin, 4 m deep (paper IV.B).
CIRCLE_RADIUS = 6.0      # m
CIRCLE_DEPTH = 4.0       # m
#: Three laps in the 300 s of Figure 7: one lap every 100 s.
CIRCLE_PERIOD = 100.0    # s
STOP_TIME = 300.0        # s
#: Communication step of the co-simulation, 10 ms.
STEP_SIZE = 0.01         # s

PAPER_EXPERIMENT = DefaultExperiment(start_time=0.0, stop_time=STOP_TIME, step_size=STEP_SIZE)

# Every target does its own set-up: a .venv with the pinned dependencies,
# then the FMUs.  `make run` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
FMUS := build/fmus/.built-stamp
# Kernel modules (#pythran export) are .py under fmus/ too: editing one rebuilds
# (and recompiles it; its compiled twins are cached by content hash beside it).
FMU_SOURCES := $(shell find fmus orchestration/build orchestration/catalog.py -name '*.py' -o -name '*.cpp' 2>/dev/null)

.PHONY: all setup build run test test-quick sweep montecarlo realism bench bench-adaptive bench-hil clean

all: run

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

$(FMUS): $(STAMP) $(FMU_SOURCES)
	$(PY) -m orchestration.cli build
	touch $(FMUS)

build: $(FMUS)

run: build
	$(PY) -m orchestration.cli paper --out results/paper

test: build
	$(PY) -m pytest -q

# The unit and single-FMU tests (tests/unit, tests/fmu): about 30 s.
test-quick: build
	$(PY) -m pytest -q -m "unit or fmu"

clean:
	rm -rf build out
	find fmus -name '*_[0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f].*.so' -delete

# Robustness study (issue 3): the paper's hydrodynamic scales, SMC and PD, 300 s,
# with the EKF in the loop (Figure 3) and with true-state feedback; about 1-2 min
# on 2 cores.  See results/robustness/README.md.
SWEEP_GRID := --grid plant.hydro_scale=0.5,0.6,0.75,1,1.5,2,3,4 --grid controller=smc,pd --stop-time 300
sweep: build
	rm -rf results/robustness/ekf_in_loop results/robustness/truth_feedback results/robustness/truth_feedback_jacobi
	$(PY) -m orchestration.cli sweep --system systems/paper.ssd $(SWEEP_GRID) --out results/robustness/ekf_in_loop
	$(PY) -m orchestration.cli sweep --system systems/truth_feedback.ssd $(SWEEP_GRID) --out results/robustness/truth_feedback
	$(PY) -m orchestration.cli sweep --system systems/truth_feedback.ssd --algorithm jacobi $(SWEEP_GRID) --out results/robustness/truth_feedback_jacobi

# Monte Carlo (issue 16): 4 scales x 2 controllers x 125 noise seeds = 1,000 runs of 30 s
# (the approach and the first part of lap 1); about 4-6 min on 2 cores.  The run folders
# are not kept in git (.gitignore).  See results/montecarlo/README.md.
MONTECARLO_GRID := --grid plant.hydro_scale=0.5,1,2,4 --grid controller=smc,pd --seeds 125 --stop-time 30
montecarlo: build
	rm -rf results/montecarlo/runs
	$(PY) -m orchestration.cli sweep --system systems/paper.ssd $(MONTECARLO_GRID) --out results/montecarlo

# Issue 12: the loop on a vehicle that is not its filter's model.  The acceptance
# cases (systems/adaptive.ssd at five scales, systems/dvl.ssd with a current and with
# per-axis drag, systems/realistic.ssd over 20 seeds, a matched twin over 20 seeds,
# systems/paper.ssd), each beside the paper's EKF on the same plant, 300 s; table,
# summary.json and figures.  About 5-10 min on 2 cores.  See results/realism/README.md.
realism: build
	$(PY) -m orchestration.studies.realism --out results/realism

# Issue 12's cost: the adaptive EKF's CPU time per step (each preset, beside the paper
# EKF) and 300 s realistic against paper runs; about 2 min.
bench-adaptive: build
	$(PY) -m benchmarks.adaptive_ekf --out results/benchmarks/adaptive_ekf.json

# Timing against issue 6's targets (full runs, per-FMU doStep, set-up, the same
# models in one process) and issue 16's (the per-step floor, one whole run, sweep
# throughput on 2 workers local and on Dask); about 8-12 min on 2 cores.
# See results/benchmarks/README.md.
bench: build
	$(PY) -m benchmarks.run_benchmarks --out results/benchmarks --baseline results/benchmarks/before/results.json

# Real time with the controller behind the HIL protocol (issue 5): 60 s at factor 1,
# with default and SCHED_FIFO scheduling; about 2.5 min.  See results/hil/README.md.
bench-hil: build
	$(PY) benchmarks/hil_realtime.py --out results/hil

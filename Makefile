# Every target does its own set-up: a .venv with the pinned dependencies (and what the
# Ecos wheel lacks: its binaries' exec bits, and libtbb12 from apt where it is missing),
# then the FMUs.  `make run` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
FMUS := build/fmus/.built-stamp
# Kernel modules (#pythran export) are .py under fmus/ too: editing one rebuilds
# (and recompiles it; its compiled twins are cached by content hash beside it).
FMU_SOURCES := $(shell find fmus orchestration/build orchestration/catalog.py -name '*.py' -o -name '*.cpp' -o -name '*.hpp' 2>/dev/null)

.PHONY: all setup build wheel sdist run missions faults path-following identify test test-quick test-exit sweep sweep-bound tune-smc tune-smc-pairs montecarlo realism evaluate tune tune-adaptive bench bench-adaptive bench-figures bench-hil bench-fmi3 bench-ensemble soak clean

all: run

$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -c constraints.txt -e '.[test,build,ros2]'
	$(PY) -m subjugator.external.ecos
	touch $(STAMP)

setup: $(STAMP)

$(FMUS): $(STAMP) $(FMU_SOURCES)
	$(PY) -m subjugator.cli build
	touch $(FMUS)

build: $(FMUS)

# A platform wheel for this machine and Python in dist/, the kernels compiled in and
# repaired to a manylinux tag (setup.py; pip builds in the checkout, so the kernels'
# twins that make build compiled are reused, and only missing ones compile).
# SUBJUGATOR_KERNELS=python makes a pure-Python wheel instead (not repaired).
wheel: $(STAMP)
	rm -rf dist/unrepaired && rm -f dist/subjugator_fmi-*.whl
	$(PY) -m pip wheel --no-deps --disable-pip-version-check --wheel-dir dist/unrepaired .
	if [ "$$(uname)" = Linux ] && ls dist/unrepaired/*-linux_*.whl >/dev/null 2>&1; then \
		$(PY) -m auditwheel repair --patcher none --wheel-dir dist dist/unrepaired/*-linux_*.whl; \
	else mv dist/unrepaired/*.whl dist/; fi
	rm -rf dist/unrepaired

# The source distribution in dist/: installing it compiles every kernel (setup.py),
# in parallel; pip -v shows each as it starts and is ready.
sdist: $(STAMP)
	rm -f dist/subjugator_fmi-*.tar.gz
	$(PY) -m build --sdist --outdir dist .

run: build
	$(PY) -m subjugator.cli paper --out results/paper

# The studies (orchestration/studies/catalogue/, `subjugator study --list`): every run in
# a run process, on all cores; add --workers N, --scheduler ADDRESS (Dask) or --resume
# through STUDY_OPTIONS, e.g. `make realism STUDY_OPTIONS=--resume`.
STUDY := $(PY) -m subjugator.cli study
STUDY_OPTIONS ?=

# The mission systems (square, station keeping, depth steps, survey), EKF in the loop,
# metrics and figures in results/missions/<name>/; about 30 s.  See results/missions/README.md.
missions: build
	$(STUDY) missions $(STUDY_OPTIONS)

test: build
	$(PY) -m pytest -q

# The unit and single-FMU tests (tests/unit, tests/fmu): about 30 s.
test-quick: build
	$(PY) -m pytest -q -m "unit or fmu"

# Every FMU through fmpy's command line and both C hosts 50 times each, the full matrix
# that `make test` runs on the PD alone (tests/external/test_clean_exit.py); about 7 min.
test-exit: build
	$(PY) -m pytest -q tests/external/test_clean_exit.py --exhaustive-exit

clean:
	rm -rf build out dist
	find fmus -name '*_[0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f][0-9a-f].*.so' -delete

# The robustness study: the paper's hydrodynamic scales, SMC and PD, 300 s, with the EKF
# in the loop (Figure 3) and with true-state feedback; then the SMC's uncertainty bound
# of eq 31 sized for the paper's 0.5-2 (1) beside 0-4 (3); about 3-4 min on 2 cores.
# See results/robustness/README.md.
sweep: build
	rm -rf results/robustness/ekf_in_loop results/robustness/truth_feedback results/robustness/truth_feedback_jacobi
	$(STUDY) robustness $(STUDY_OPTIONS)
	$(MAKE) sweep-bound

sweep-bound: build
	rm -rf results/robustness/uncertainty_bound
	$(STUDY) uncertainty-bound $(STUDY_OPTIONS)

# How the previous revision's SMC gains were chosen with the scale allocation (results/robustness/
# smc_tuning_saturation/ but pairs_*, see results/robustness/README.md); about 4 min on 2 cores.
# The re-tuning for the pairs allocation (the defaults of fmus/controller/sliding_mode.py):
# truth feedback on the Jacobi master, 20 s, then the chosen gains with the EKF in the loop,
# 300 s, with scale and pairs.  Neither keeps its run folders.
TUNED := results/robustness/smc_tuning_saturation
tune-smc-pairs: build
	rm -rf $(TUNED)/pairs_truth_jacobi $(TUNED)/pairs_ekf_in_loop
	$(STUDY) smc-tuning-pairs $(STUDY_OPTIONS)
	rm -rf $(TUNED)/pairs_*/runs

tune-smc: build
	rm -rf $(TUNED)
	$(STUDY) smc-tuning $(STUDY_OPTIONS)
	rm -rf $(TUNED)/*/runs

# Monte Carlo: 4 scales x 2 controllers x 125 noise seeds = 1,000 runs of 30 s (the
# approach and the first part of lap 1); about 4-6 min on 2 cores.  The run folders
# are not kept in git (.gitignore).  See results/montecarlo/README.md.
montecarlo: build
	rm -rf results/montecarlo/runs
	$(STUDY) montecarlo $(STUDY_OPTIONS)

# The realism study: the loop on a vehicle that is not its filter's model.  The
# acceptance cases (systems/adaptive.ssd at five scales, systems/dvl.ssd with a current
# and with per-axis drag, systems/realistic.ssd over 20 seeds, a matched twin over 20
# seeds, systems/paper.ssd), each beside the paper's EKF on the same plant, 300 s;
# table, summary.json and figures.  About 5-10 min on 2 cores.  See results/realism/README.md.
realism: build
	$(STUDY) realism $(STUDY_OPTIONS)

# System identification: the excitation missions flown on systems/realistic.ssd, the
# parameters identified from the fit runs (identified.ssv, report.md) and scored against the
# plant's truth (acceptance.md), then again on the plant without its unmodelled forces and
# current drift (quiet_plant/); the run folders (runs/) are not in git.  See
# results/identification/README.md.
# Thruster faults over 20 seeds (detection, isolation, re-settling; about 5 min on 2
# cores).  See results/thruster_faults/README.md.
faults: build
	$(PY) -m subjugator.studies.thruster_faults --seeds 20 --out results/thruster_faults

# The evaluation's path-following part alone (make evaluate runs it too; about 4 min).
path-following: build
	$(PY) -m subjugator.studies.path_following --seeds 20 --out results/evaluation/path_following

identify: build
	rm -rf results/identification/runs results/identification/quiet_plant/runs
	$(PY) -m subjugator.identification.acceptance --out results/identification --max-nfev 15
	$(PY) -m subjugator.identification.acceptance --out results/identification/quiet_plant --quiet-plant --max-nfev 15

# The evaluation: SMC, PD and the feedback-linearising cascaded PD, each with the paper
# EKF and the adaptive EKF, over the held-out scenarios of
# orchestration/studies/scenarios/library.toml x 20 seeds, paired; report.md (means,
# bootstrap CIs, worst cases, paired tests, per-instant consistency), summary.json and
# figures in results/evaluation/; its run folders (not in git) let STUDY_OPTIONS=--resume
# finish an interrupted one.  See results/evaluation/README.md for its size and time.
evaluate: build
	$(STUDY) evaluate $(STUDY_OPTIONS)
	$(PY) -m subjugator.studies.path_following --seeds 20 --out results/evaluation/path_following

# Tuning as a procedure (orchestration/studies/tuning.py says the objectives): Nelder-Mead
# (scipy) on log factors of the defaults, over the tuning scenarios of the library only;
# history.csv and result.json per target in results/tuning/<target>/; a rerun repeats
# no evaluation it has (their runs are kept, not in git).  The default budget is hours
# on 2 cores; results/tuning/README.md says what was run.
TUNE_TARGETS ?= smc pd flpd ekf_noise
TUNE_OPTIONS ?= --budget 40 --seeds 4
tune: build
	$(PY) -m subjugator.studies.tuning $(TUNE_TARGETS) $(TUNE_OPTIONS) --out results/tuning

# The adaptive EKF's noise factors, one target per preset, each on the tuning scenarios of
# its plant, for consistency: 20 seeds (the per-instant band is that of 20 runs).  The
# presets' factors (fmus/estimator/adaptive_noise.py) and usbl.ssd's process_noise_scale are these
# targets' result.json.  The one-knob targets have the smaller budget.
tune-adaptive: build
	$(PY) -m subjugator.studies.tuning adaptive_realistic adaptive_dvl --budget 14 --seeds 20 --out results/tuning
	$(PY) -m subjugator.studies.tuning adaptive_no_dvl adaptive_usbl --budget 8 --seeds 20 --out results/tuning

# The adaptive EKF's cost: its CPU time per step (each preset, beside the paper
# EKF) and 7 pairs of 300 s realistic and paper runs (the median ratio: single pairs
# vary by +-0.1 on a shared 2-core machine); about 3 min.
bench-adaptive: build
	$(PY) -m benchmarks.adaptive_ekf --out results/benchmarks/adaptive_ekf.json

# Timing against the performance targets (full runs, per-FMU doStep, set-up, the same
# models in one process; the per-step floor, one whole run, sweep
# throughput on 2 workers local and on Dask); about 8-12 min on 2 cores.
# See results/benchmarks/README.md.
bench: build
	$(PY) -m benchmarks.run_benchmarks --out results/benchmarks --baseline results/benchmarks/before/results.json

# What the figures add to a run: the default `subjugator run` against the same run with
# --no-plots, 5 alternating pairs of fresh processes; about 4-10 min.  See results/benchmarks/README.md.
bench-figures: build
	$(PY) -m benchmarks.figures_cost --out results/benchmarks/figures.json

# fmpy simulate 50 times on every FMI 3.0 FMU (the proxies against their stand-in board
# and node), the aborts counted; about 25 min.  See results/benchmarks/README.md.
bench-fmi3: build
	$(PY) -m benchmarks.fmi3_simulate --out results/benchmarks

# The ensemble executor against the process executor: the Monte Carlo grid (1,000 runs)
# at the paper's 300 s through both, alternated scale by scale; about 25-30 min on 2 idle
# cores (the process side is most of it).  See results/benchmarks/README.md.
bench-ensemble: build
	$(PY) -m benchmarks.ensemble_throughput --out results/benchmarks/ensemble.json

# 10,000 Monte Carlo runs of 30 s through the process executor and then the ensemble
# executor, 2 workers: RSS against runs, crashes, leaked processes and scratch folders,
# every result present and a sample of 20 equal to their rerun alone.  About 36 min on
# 2 cores (21 min the process side, 15 the ensemble; longer on a shared machine); a
# smaller soak: make soak SOAK_RUNS=1000.  See results/benchmarks/README.md.
SOAK_RUNS ?= 10000
soak: build
	$(PY) -m benchmarks.soak --runs $(SOAK_RUNS) --out results/benchmarks/soak.json

# Real time with the controller behind the HIL protocol: 60 s at factor 1,
# with default and SCHED_FIFO scheduling; about 2.5 min.  See results/hil/README.md.
bench-hil: build
	$(PY) benchmarks/hil_realtime.py --out results/hil

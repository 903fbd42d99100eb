# The front door.  The README's two commands:
#   make run    the main job (installs what is missing, builds, runs, reports)
#   make test   the whole test suite (installs what is missing, builds, runs ctest)
# Other targets: deps, configure, build, bench, scale, soak, stability, biaxial, study, failure, ensemble, engines,
#                clean, help.
# Variables: PYTHON (interpreter with numpy/matplotlib/pytest; found if unset),
#            RUN_ARGS (options of the main job, e.g. RUN_ARGS="--cycles 1 --no-friction"),
#            BUILD (build folder, default build), JOBS (parallel jobs), NP (MPI ranks),
#            SIZE (stability cases: small or full, default small),
#            ENGINE (the engine of `make run`: liggghts, default, or lammps: build/lmp-soilbag),
#            BENCH_ARGS (options of bench/run_benchmarks.py, e.g. "--only deck_cyclic --baseline old"),
#            SOAK_ARGS (options of bench/soak.py, e.g. "--cycles 5 --B 0.2 --H 0.06 --count 100"),
#            SCALE_ARGS (options of bench/structure_scale/bench.py, e.g. "--parts scale --sizes 2 16"),
#            FAILURE_ARGS (options of python3 -m soilbag failure, e.g. "--seeds 1 2 --jobs 1"),
#            ENSEMBLE_ARGS (options of python3 -m soilbag ensemble, e.g. "--seeds 1 2 3 -- --cycles 1"),
#            ENGINES_ARGS (options of python3 -m soilbag engines, e.g. "--seeds 3 4 5 6"),
#            STUDY_PART (make study: accuracy, quasistatic or both, default both).

BUILD ?= build
JOBS ?= $(shell nproc 2>/dev/null || echo 2)
NP ?= 2
ENGINE ?= liggghts
SIZE ?= small
PYTHON ?=
CMAKE_ARGS ?=
RUN_ARGS ?=
BENCH_ARGS ?=
SOAK_ARGS ?=
SCALE_ARGS ?=
STUDY_PART ?= both

export PYTHONPATH := $(CURDIR)/postproc$(if $(PYTHONPATH),:$(PYTHONPATH))
export PYTHONDONTWRITEBYTECODE := 1

# Resolved when a recipe runs (after `deps`), so a fresh machine gets Debian's python3.
py = $(shell PYTHON='$(PYTHON)' scripts/find-python)

.PHONY: all run test deps configure build bench scale soak stability biaxial study failure ensemble engines clean help

all: build

help:
	@sed -n '1,/^$$/p' Makefile

deps:
	@scripts/ensure-deps

configure: deps
	@py="$(py)"; [ -n "$$py" ] || exit 1; \
	if [ ! -f $(BUILD)/CMakeCache.txt ] || ! grep -qx "SOILBAG_PYTHON:FILEPATH=$$py" $(BUILD)/CMakeCache.txt; then \
	  cmake -S . -B $(BUILD) -DSOILBAG_PYTHON="$$py" $(CMAKE_ARGS); \
	fi

build: configure
	@cmake --build $(BUILD) -j $(JOBS)

test: build
	@cd $(BUILD) && ctest --output-on-failure --timeout 900 -j $(JOBS)

run: build
	@"$(py)" -m soilbag run --build $(BUILD) --np $(NP) --engine $(ENGINE) $(RUN_ARGS)

bench: build
	@"$(py)" bench/run_benchmarks.py --build $(BUILD) $(BENCH_ARGS)

# Structures at scale (issue 15; docs/large_scenes.md): cost per particle-step at 10^3-10^5
# particles, 1 and 2 ranks, the engine's own part, processor grids and fix balance (LAMMPS) on a
# tall wall, the physics at 1, 2 and 4 ranks; runs/bench/structure_scale/structure_scale.md
scale: build
	@"$(py)" bench/structure_scale/bench.py --build $(BUILD) --out runs/bench/structure_scale $(SCALE_ARGS)

# Soak (issue 12; docs/soak.md): 20 cycles of the paper's test, lost particles, the energy balance
# per cycle and the ranks' memory over time; SOAK_ARGS="--B 0.2 --H 0.06 --count 100" for a smaller bag
soak: build
	@"$(py)" bench/soak.py --build $(BUILD) --np $(NP) --out runs/soak $(SOAK_ARGS)

# the stiff and extreme cases (docs/stability.md); SIZE=full for the paper's sample
stability: build
	@"$(py)" -m soilbag stability --size $(SIZE) --np $(NP) --build $(BUILD) --out runs/stability

# The biaxial study of the soil alone: regenerates the calibrated phi_s, c_s
# (postproc/soilbag/data/soil_strength.json, committed; docs/biaxial.md).
biaxial: build
	@"$(py)" -m soilbag biaxial --build $(BUILD) --np $(NP) --out runs/biaxial \
	  --strength-file postproc/soilbag/data/soil_strength.json

# Error against run time of the cyclic test, in two parts (STUDY_PART: accuracy, quasistatic
# or both, the default): the sweep of time step, rate, damping and servo gain (docs/accuracy.md,
# postproc/soilbag/data/accuracy.json; about an hour on 2 cores) and the equilibrium-controlled
# loading with the converged default (docs/quasistatic.md, postproc/soilbag/data/quasistatic.json;
# about 1.5 hours on 2 cores); resumable, the data files committed (the main job's report quotes them)
study: build
	@"$(py)" -m soilbag study run --part $(STUDY_PART) --no-resolution --build $(BUILD)
	@"$(py)" -m soilbag study report --part $(STUDY_PART) --build $(BUILD)

# Soilbags compressed to failure against the paper's strength formula (docs/failure.md):
# 3 aspect ratios x 3 seeds x 3 fabric strengths, a stiff fabric and a rate check, two runs
# side by side at 1 rank each (resumable; about 15 minutes on 2 cores)
failure: build
	@"$(py)" -m soilbag failure --build $(BUILD) --out runs/failure $(FAILURE_ARGS)

# The paper's cyclic test over 8 independently generated samples (issue 13): mean, sd and
# 95 % interval of every report output; runs/ensemble/results.md (resumable; about 30 minutes
# on 2 cores; ENSEMBLE_ARGS="--seeds 1 2 3 -- --cycles 1" for a shorter one)
ensemble: build
	@"$(py)" -m soilbag ensemble --build $(BUILD) --out runs/ensemble --publish $(ENSEMBLE_ARGS)

# The reduced paper test in LIGGGHTS, in LAMMPS and in a LIGGGHTS twin over 20 generated
# samples (issue 16): paired differences with 95 % intervals; runs/engines/results.md and
# engines.png (resumable; about 11 minutes on 2 cores; needs build/lmp-soilbag)
engines: build
	@"$(py)" -m soilbag engines --build $(BUILD) --out runs/engines $(ENGINES_ARGS)

clean:
	rm -rf $(BUILD) runs

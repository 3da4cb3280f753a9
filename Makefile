# slipguard: `make demo` runs the main job, `make test` passes the tests. Both set themselves up
# on a fresh clone (Python 3.11, gcc and make are all they need).
PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.slipguard-deps
EXT    := $(VENV)/.slipguard-ext
OUT    ?= out
CC     ?= gcc

.PHONY: all install codegen codegen-check envelope schedule test test-quick misra demo reproduce bench bench-peers campaign clean tools ctest fuzz

all: install

# The virtual environment with the project's pinned dependencies (once per pyproject change).
# Installing it builds the extension too, so the extension's stamp is touched with it.
$(STAMP): pyproject.toml setup.py
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q 'setuptools>=69' wheel 'cffi==2.0.0'  # the build's own requirements
	$(PY) -m pip install -q --no-build-isolation -e '.[test]'
	touch $(STAMP) $(EXT)

# Rebuild the cffi extension from the committed generated/ C (about 20 s of gcc, no
# downloads) when that C or its build script changed since the last build.
EXT_INPUTS := $(wildcard generated/*.c generated/*.h generated/*.cdef) bindings/build_ffi.py
$(EXT): $(STAMP) $(EXT_INPUTS)
	@if [ -f $(EXT) ] && [ -z "$$(find $(STAMP) $(EXT_INPUTS) -newer $(EXT))" ]; then \
	  : "the venv's set-up just built it"; \
	else \
	  echo "$(PY) -m pip install -q --no-build-isolation --no-deps -e ."; \
	  $(PY) -m pip install -q --no-build-isolation --no-deps -e . && touch $(EXT); \
	fi

install: $(EXT)

# Regenerate the C filters of every vehicles/*.toml into generated/ (reads, never refits, the
# committed generated/<name>.envelope.toml).
codegen: $(STAMP)
	$(PY) -m slipguard.cli codegen

# Refit the MPREl of every vehicles/*.toml into generated/<name>.envelope.toml (seconds; then
# run make codegen so the C filters use it).
envelope: $(STAMP)
	$(PY) -m slipguard.cli fit-envelope

# Refit the safe set over speed and friction into generated/marty-bounded.schedule.toml (about
# 2 min on 2 cores; the one-step scheduled filter reads it).
schedule: $(STAMP)
	$(PY) -m slipguard.cli fit-schedule

# The committed generated/ must be exactly what codegen writes.
codegen-check: codegen
	@git diff --exit-code --stat -- generated/ || \
	  (echo "generated/ differs from what make codegen writes: commit the regenerated files"; exit 1)

# clang, valgrind and cppcheck (its MISRA addon) for the C checks: installed with apt-get when
# missing and we are root (as in CI); otherwise said and skipped.
tools:
	@for tool in clang valgrind cppcheck; do \
	  if ! command -v $$tool >/dev/null; then \
	    if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	      echo "tools: $$tool missing, installing it with apt-get"; \
	      (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$tool \
	        >/dev/null) || echo "tools: apt-get could not install $$tool"; \
	    else echo "tools: $$tool missing and not root: its checks are skipped"; fi; \
	  fi; \
	done

# The C-only harness (no Python): strict builds with gcc and clang, bad input, two filters in
# one program, fuzzing under ASan+UBSan. FUZZ_N inputs (make fuzz: the full 10^6).
FUZZ_N ?= 100000
ctest: tools
	FUZZ_N=$(FUZZ_N) FUZZ_CARS="$(FUZZ_CARS)" bash tests/c/run_ctest.sh

# make fuzz: every harness with 10^6 inputs, every published car's builds fuzzed (make ctest
# fuzzes one car's, the BMW's, standing for both: their C differs only in its numbers)
fuzz:
	$(MAKE) ctest FUZZ_N=1000000 FUZZ_CARS="bmw320i_ escort_"

# The generated C on 32-bit ARM (examples/ecu, make cross and make qemu there): bare-metal
# objects for Cortex-M7 and Cortex-R5 (sizes, .data/.bss 0, stack) and the ARM Linux build run
# under qemu-arm against x86-64. Its Debian toolchains (about 800 MB) are installed with apt-get
# when missing and we are root; then the tables are printed and tests/test_cross.py (marked
# cross, which make test leaves out: about 100 s) checks them.
CROSS_TOOLS := arm-none-eabi-gcc:gcc-arm-none-eabi \
               arm-linux-gnueabihf-gcc:gcc-arm-linux-gnueabihf qemu-arm:qemu-user
.PHONY: cross
cross: install
	@missing=""; for t in $(CROSS_TOOLS); do command -v $${t%%:*} >/dev/null || \
	  missing="$$missing $${t#*:}"; done; \
	[ -f /usr/include/newlib/math.h ] || missing="$$missing libnewlib-arm-none-eabi"; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "cross: installing$$missing with apt-get"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing \
	      >/dev/null; \
	  else echo "cross: missing$$missing and not root: install them (Debian)"; exit 1; fi; \
	fi
	$(MAKE) -s -C examples/ecu cross qemu
	$(PY) -m pytest -q -m cross tests/test_cross.py

# The full gate: the C harness with sanitizers, then every test but the ARM toolchain checks
# (make cross) and the MISRA run (make misra), on both cores (tests/test_codegen.py checks that codegen writes exactly the
# committed generated/, so no separate codegen run).
test: tools install ctest
	$(PY) -m pytest -q -n 2 --dist loadfile -m "not cross and not misra" tests

# MISRA C:2012 over every generated C file (cppcheck's addon, installed by make tools; about
# 100 s on two cores): its own tier, which CI runs after make test.
misra: tools install
	$(PY) -m pytest -q -m misra tests/test_misra.py

# The inner loop: the Python tests not marked slow (no codegen, no compiling), without the C
# harness (32 s on a fresh clone here).
test-quick: install
	$(PY) -m pytest -q -n 2 --dist loadfile -m "not slow and not cross" tests

# The main job: the safe set, the paper's scenarios, the figure-8, the intervention figures and
# the headline table on a sample of the held-out campaign (a few minutes).
demo: install
	$(PY) -m slipguard.demo --out $(OUT)

# The rest behind docs/results.md: the scheduled and friction-aware runs, every filter side by
# side, a short benchmark (the campaign is make campaign).
reproduce: install
	$(PY) -m slipguard.reproduce --out $(OUT)

bench: install
	$(PY) -m slipguard.bench

# slipguard beside OSQP, DAQP, Clarabel and CBFpy (JAX) on the same problem and states; installs
# pyproject's optional peers extra into the venv when missing (about 600 MB, once).
bench-peers: install
	@$(PY) -c "import osqp, daqp, cbfpy, qpax, jax" 2>/dev/null || $(PY) -c "import tomllib; \
	  print(*tomllib.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']['peers'])" \
	  | xargs $(PY) -m pip install -q
	$(PY) -m slipguard.bench_peers

# The robustness campaign on held-out seed 20000 (10000-19999 have been reported on): 1000
# constant-friction + 500 friction-drop episodes, each by the oracle and the filters of the
# README's table and docs/results.md's, then the headline table (about 25 min on 2 cores).
CAMPAIGN_FILTERS ?= driver,paper,one-step,fixed,fixed-switch,friction-aware,friction-aware-switch
campaign: install
	nice $(PY) -m slipguard.cli campaign --set both --episodes 1000 --drop-episodes 500 \
		--seed 20000 --filters $(CAMPAIGN_FILTERS) --out $(OUT)/campaign

# The filter as FMI 2.0 co-simulation FMUs (sources inside, a linux64 binary; the FMI headers
# come from fmpy, a test dependency): out/fmu/marty.fmu (fixed) and out/fmu/marty_sched.fmu.
.PHONY: fmu
fmu: install
	$(PY) -m slipguard.cli fmu --out $(OUT)/fmu
	$(PY) -m slipguard.cli fmu --filter fixed --out $(OUT)/fmu
	$(PY) -m slipguard.cli fmu --filter scheduled --out $(OUT)/fmu

clean:
	rm -rf build $(OUT) .pytest_cache slipguard/*.so slipguard/_generated.c

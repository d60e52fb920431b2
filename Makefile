# gaitcore: the two commands a fresh machine needs are `make demo` and `make test`.
# Both bootstrap .venv from pyproject.toml and install Icarus Verilog when it is missing.

PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
JOBS   ?= 2
TESTS  ?= tests

.PHONY: demo test test-slow synth bench docs tools venv clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
	  { echo "gaitcore needs Python >= 3.11 (found $$($(PYTHON) --version))"; exit 1; }
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[all]'
	touch $(STAMP)

tools:
	@bash scripts/ensure-tools.sh

# The main job.
demo: venv tools
	$(BIN)/gaitcore demo --out runs/demo --video

# The default test run (under ~20 minutes on 2 cores).
# Under CI=true every simulator is required and "no tests collected" (pytest's exit 5) fails.
test: venv tools
	. scripts/env.sh && $(BIN)/python -m pytest -n $(JOBS) -m "not slow and not synth" $(TESTS); \
	  rc=$$?; if [ $$rc -eq 5 ]; then echo "pytest: no tests collected"; \
	  case "$$CI" in true|1|yes) ;; *) rc=0 ;; esac; fi; exit $$rc

# Long checks: long episodes, full sweeps.
test-slow: venv tools
	. scripts/env.sh && $(BIN)/python -m pytest -n $(JOBS) -m slow tests

# Synthesis and place-and-route of every core (ECP5, yowasp; about an hour on 2 cores).
# The figures themselves: gaitcore synth --json build/synth/synth.json (docs/performance.md).
synth: venv
	. scripts/env.sh && $(BIN)/python -m pytest -n $(JOBS) -m synth tests

clean:
	rm -rf build runs/demo .pytest_cache

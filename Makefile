# Every target works as the first command after a clone: it depends on `setup`,
# which installs SWI-Prolog (Debian) when missing and the project into .venv.

PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
QBO    := $(VENV)/bin/qbo
STAMP  := $(VENV)/.setup-done
SUDO   := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: setup test lint prolog-test run-experiment1 run-experiment2 run-mission serve train eval bench golden clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@command -v swipl >/dev/null 2>&1 || { \
	  echo "setup: installing SWI-Prolog from Debian (swi-prolog-nox)"; \
	  $(SUDO) apt-get update && \
	  $(SUDO) apt-get install -y --no-install-recommends swi-prolog-nox; }
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "Python >= 3.11 needed, found " + sys.version'
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[dev,dask]'
	@touch $@

test: setup
	$(VENV)/bin/ruff check .
	$(PY) -m pytest -q

lint: setup
	$(VENV)/bin/ruff check .

prolog-test: setup
	swipl -g 'load_test_files([]), run_tests' -t halt prolog/decide.pl
	swipl -g 'load_test_files([]), run_tests' -t halt prolog/beliefs.pl

run-experiment1: setup
	$(QBO) run experiment1 --out runs/experiment1

run-experiment2: setup
	$(QBO) run experiment2 --out runs/experiment2

# red, then blue, then home (data/scenarios/mission1.toml), by beliefs.pl's mission/3
run-mission: setup
	$(QBO) run mission1 --program prolog/beliefs.pl --out runs/mission1

serve: setup
	$(QBO) serve experiment1 --port 50001

train: setup
	$(QBO) train

eval: setup
	$(QBO) eval --n 30 --noise 0 1 --out runs/eval

bench: setup
	$(QBO) bench --out bench.json

# Rewrite tests/golden/ from fresh runs (review the diff before committing it).
golden: setup
	$(PY) -m tests.regenerate_golden

clean:
	rm -rf $(VENV) runs bench.json .pytest_cache .ruff_cache

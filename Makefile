# Two commands set everything up: `make paper` (the paper experiment) and `make test`.
# Each creates .venv with the package installed (editable) when it is missing; the install
# compiles the native closed loop (cpp/, a few minutes on two cores) when a C++ compiler is
# there, and says in one line whether it is on. A change to the C++ sources reinstalls.
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed-stamp
OUT ?= results/paper
PYTEST_ARGS ?=
BENCH_ARGS ?=

.PHONY: paper test bench bench-quick profile lint typecheck venv clean

venv: $(STAMP)

NATIVE_SOURCES := CMakeLists.txt cmake/cmeel_prefixes.py $(wildcard cpp/*.cpp cpp/*.hpp)

$(STAMP): pyproject.toml $(NATIVE_SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,dev]"
	$(PY) -c "from smcvel_pin.sim import native; print(native.describe())"
	touch $(STAMP)

paper: $(STAMP)
	$(VENV)/bin/smcvel-pin paper --out $(OUT)

test: $(STAMP)
	$(PY) -m pytest -n 2 $(PYTEST_ARGS)

bench: $(STAMP)
	$(PY) benchmarks/run.py --json results/bench.json --figure results/bench.png $(BENCH_ARGS)

bench-quick: $(STAMP)
	$(PY) benchmarks/run.py --quick

profile: $(STAMP)
	$(PY) benchmarks/run.py profile

lint: $(STAMP)
	$(VENV)/bin/ruff check smcvel_pin tests benchmarks examples
	$(VENV)/bin/ruff format --check smcvel_pin tests benchmarks examples

typecheck: $(STAMP)
	$(VENV)/bin/mypy smcvel_pin

clean:
	rm -rf $(VENV) results test-artifacts .pytest_cache .mypy_cache .ruff_cache

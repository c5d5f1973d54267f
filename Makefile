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

.PHONY: paper test bench bench-quick profile lint typecheck venv docs clean wheel wheel-check

venv: $(STAMP)

NATIVE_SOURCES := CMakeLists.txt cmake/cmeel_prefixes.py $(wildcard cpp/*.cpp cpp/*.hpp)

$(STAMP): pyproject.toml $(NATIVE_SOURCES)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[test,dev,jit]"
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

# The documentation site, built with warnings as errors into docs/_build/html (the gallery's
# examples run during the build). The docs extra's packages (pyproject.toml) are installed
# into .venv when missing, without reinstalling (recompiling) the package itself.
DOCS_STAMP := $(VENV)/.docs-stamp
DOCS_REQS := $(PY) -c "import sys; t = __import__('tomllib' if sys.version_info >= (3, 11) \
	else 'tomli'); print(*t.load(open('pyproject.toml', 'rb'))['project']['optional-dependencies']['docs'], sep='\n')"
$(DOCS_STAMP): $(STAMP) pyproject.toml
	$(DOCS_REQS) > $(VENV)/docs-requirements.txt
	$(PY) -m pip install --quiet -r $(VENV)/docs-requirements.txt
	touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	$(PY) -m sphinx -b html -W --keep-going docs docs/_build/html
	@echo "the site: docs/_build/html/index.html"

lint: $(STAMP)
	$(VENV)/bin/ruff check smcvel_pin tests benchmarks examples
	$(VENV)/bin/ruff format --check smcvel_pin tests benchmarks examples

typecheck: $(STAMP)
	$(VENV)/bin/mypy smcvel_pin

# Wheels a user installs without a compiler (packaging/build_wheels.sh): the sdist, and from
# it one repaired manylinux wheel with the native loop inside per CPython of PYTHONS, into
# dist/ (cp310, cp311, and one cp312-abi3 for 3.12+; 3-6 min of compiling each on 2 cores).
PYTHONS ?= 3.10 3.11 3.12
wheel:
	PYTHONS="$(PYTHONS)" bash packaging/build_wheels.sh

# The wheel of $(PYTHON) built from the sdist, installed into a fresh venv without a
# compiler and used from outside the checkout (packaging/check_wheel.sh; CI runs it).
wheel-check:
	PYTHON="$(PYTHON)" bash packaging/check_wheel.sh

clean:
	rm -rf $(VENV) results test-artifacts .pytest_cache .mypy_cache .ruff_cache docs/_build docs/auto_examples dist

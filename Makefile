# usrt: `make demo` runs usrt-run on the bundled sweep, `make test` runs every test,
# `make bench` the benchmarks. Each installs what it needs first. All of them share one
# build tree (build/<python>/, pyproject.toml's build-dir): the editable install builds the
# Python module there, ctest and the benchmarks their own targets, each incrementally.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
JOBS   ?= 2
# the build tree of the venv's Python (evaluated once the venv exists)
BUILD   = build/$(shell $(PY) -c 'import sys; print(sys.implementation.cache_tag)')

SOURCES := $(shell find cpp python firmware_sim benchmarks -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.py' -o -name '*.eds' -o -name 'CMakeLists.txt' \)) \
           CMakeLists.txt pyproject.toml
# the editable install, configured with the test and benchmark targets (built on request)
INSTALL := -m pip install -q --no-build-isolation \
           -Ccmake.define.USRT_BUILD_TESTS=ON -Ccmake.define.USRT_BUILD_BENCHMARKS=ON -Cbuild.tool-args=-j$(JOBS)

.PHONY: demo test bench cpp-test py-test stub check-stub test-sundials7 system clean

demo: $(VENV)/.installed
	$(VENV)/bin/usrt-run --trajectory examples/sweep.csv --plot

test: cpp-test py-test check-stub

bench: $(VENV)/.installed
	cmake --build $(BUILD) --target bench_engine -j $(JOBS)
	$(PY) benchmarks/run.py --engine $(BUILD)/benchmarks/bench_engine
	$(PY) benchmarks/can_loop.py
	$(PY) benchmarks/tracking.py
	$(PY) benchmarks/body_moment.py

system:
	scripts/install-system-packages

$(VENV)/.requirements: pyproject.toml | system
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q "scikit-build-core>=0.10" "pybind11>=2.12"
	touch $@

$(VENV)/.installed: $(SOURCES) $(VENV)/.requirements
	$(PY) $(INSTALL) -e '.[test]'
	touch $@

cpp-test: $(VENV)/.installed
	cmake --build $(BUILD) --target usrt_tests -j $(JOBS)
	ctest --test-dir $(BUILD) --output-on-failure

# on $(JOBS) pytest-xdist workers; the wall-clock tests in one group on one of them (tests/conftest.py)
py-test: $(VENV)/.installed
	$(PY) -m pytest -n $(JOBS) --dist loadgroup

# python/usrt/_core.pyi is generated from the built module (pybind11-stubgen): `make stub`
# writes it, `make check-stub` (part of `make test`) fails when the committed one differs
stub: $(VENV)/.installed
	$(PY) scripts/core_stub.py --write

check-stub: $(VENV)/.installed
	$(PY) scripts/core_stub.py --check

# the engine against SUNDIALS 7 (scripts/test-sundials7: built from PyPI source, C++ and Python tests)
test-sundials7: system
	scripts/test-sundials7

clean:
	rm -rf build $(VENV) usrt-out

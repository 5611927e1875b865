# usrt: `make demo` runs usrt-run on the bundled sweep, `make test` runs every test,
# `make bench` the benchmarks. Each installs what it needs first.

PYTHON ?= python3
VENV   ?= .venv
PY     := $(VENV)/bin/python
BUILD  := build/cpp
JOBS   ?= 2

SOURCES := $(shell find cpp python firmware_sim -type f \( -name '*.cpp' -o -name '*.hpp' -o -name '*.py' -o -name '*.pyi' -o -name '*.eds' \)) \
           CMakeLists.txt pyproject.toml

.PHONY: demo test bench cpp-test py-test system clean

demo: $(VENV)/.installed
	$(VENV)/bin/usrt-run --trajectory examples/sweep.csv --plot

test: cpp-test py-test

bench: $(VENV)/.installed
	cmake -S . -B build/bench -DCMAKE_BUILD_TYPE=Release -DUSRT_BUILD_BENCHMARKS=ON
	cmake --build build/bench -j $(JOBS)
	$(PY) benchmarks/run.py --engine build/bench/benchmarks/bench_engine
	$(PY) benchmarks/can_loop.py

system:
	scripts/install-system-packages

$(VENV)/.installed: $(SOURCES) | system
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

cpp-test: system
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DUSRT_BUILD_TESTS=ON
	cmake --build $(BUILD) -j $(JOBS)
	ctest --test-dir $(BUILD) --output-on-failure

py-test: $(VENV)/.installed
	$(PY) -m pytest

clean:
	rm -rf build $(VENV) usrt-out

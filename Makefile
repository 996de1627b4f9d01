# The two commands a user needs: `make demo` and `make test`. Everything else is a step of those.
PY        := /usr/bin/python3
VENV      := .venv
VPY       := $(VENV)/bin/python
BUILD     := build
JOBS      ?= 2
EXT       := $(shell $(PY) -c "import sysconfig;print(sysconfig.get_config_var('EXT_SUFFIX'))" 2>/dev/null)
CORE      := AppelWorkbench/_appel$(EXT)
CPP_SRC   := $(shell find AppelWorkbench/cpp tests/cpp -name '*.cpp' -o -name '*.h') CMakeLists.txt
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: all deps venv build demo test test-cpp test-engine test-freecad test-sanitize fuzz bench clean gallery bench-venv bench-rays bench-plot

all: build

deps:
	@bash scripts/setup-debian.sh

$(VENV)/.stamp: requirements-dev.txt | deps
	$(PY) -m venv --system-site-packages $(VENV)
	$(VPY) -m pip install -q --disable-pip-version-check -r requirements-dev.txt
	@touch $@

venv: deps $(VENV)/.stamp

$(CORE): $(VENV)/.stamp $(CPP_SRC)
	cmake -S . -B $(BUILD) -DCMAKE_BUILD_TYPE=Release -DPython_EXECUTABLE=$(PY) \
	      -Dnanobind_DIR=$$($(VPY) -m nanobind --cmake_dir) -DAPPEL_SANITIZE=OFF >/dev/null
	cmake --build $(BUILD) -j $(JOBS)
	cp $(BUILD)/_appel$(EXT) $(CORE)

build: deps $(CORE)

demo: build
	$(PY) bin/appel demo -o out/demo

test: build test-cpp test-engine test-freecad

test-cpp: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

test-engine: build
	$(VPY) -m pytest -q $(wildcard tests/engine tests/output)

test-freecad: build
	$(VPY) -m pytest -q tests/freecad

test-sanitize: venv
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPython_EXECUTABLE=$(PY) \
	      -Dnanobind_DIR=$$($(VPY) -m nanobind --cmake_dir) -DAPPEL_SANITIZE=ON >/dev/null
	cmake --build build-asan -j $(JOBS) --target appel_tests
	cd build-asan && ctest --output-on-failure

gallery: build
	$(PY) resources/examples/gallery.py

# The bench venv: peers that need numpy 2 (embreex, ...) kept away from FreeCAD's numpy 1.24.
BENCH_VENV := .venv-bench
$(BENCH_VENV)/.stamp: bench/requirements.txt
	$(PY) -m venv $(BENCH_VENV)
	$(BENCH_VENV)/bin/pip install -q --disable-pip-version-check -r bench/requirements.txt
	@touch $@

bench-venv: $(BENCH_VENV)/.stamp

# Ray engine throughput against embreex on the same rays (bench/results/rays.json).
bench-rays: build bench-venv
	$(PY) bench/bench_rays.py

# Pen-path optimization against vpype linesort (bench/results/plot.json).
bench-plot: build bench-venv
	$(VPY) bench/bench_plot.py

clean:
	rm -rf $(BUILD) build-asan $(CORE) out

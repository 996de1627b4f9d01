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

.PHONY: all deps venv build demo test test-cpp test-engine test-freecad test-sanitize fuzz bench clean gallery bench-venv bench-rays bench-plot bench-hlr bench-walls test-hlr-full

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
	# A new file renamed over the old: a FreeCAD or test run that has the module loaded keeps its copy
	# (copying over a loaded shared library in place crashes that process).
	cp $(BUILD)/_appel$(EXT) $(CORE).tmp && mv -f $(CORE).tmp $(CORE)

build: deps $(CORE)

demo: build
	$(PY) bin/appel demo -o out/demo

test: build test-cpp test-engine test-freecad

test-cpp: build
	cd $(BUILD) && ctest --output-on-failure -j $(JOBS)

# The Python tiers on $(JOBS) pytest-xdist workers, each test file on one worker (its module fixtures,
# e.g. a loaded STEP model, built once); JOBS=1 runs them in this process.
PYTEST_JOBS := $(if $(filter 1,$(JOBS)),-p no:xdist,-n $(JOBS) --dist loadfile)

test-engine: build
	$(VPY) -m pytest -q $(PYTEST_JOBS) $(wildcard tests/engine tests/output)

test-freecad: build
	$(VPY) -m pytest -q $(PYTEST_JOBS) tests/freecad

# ASan + UBSan: the C++ tests, then the corpus through the sanitized module. The module is loaded into
# the ordinary python with the ASan runtime preloaded (it must come first); leak checks are off
# because CPython itself keeps allocations alive at exit. The sanitized .so goes into a symlinked copy
# of the tree under build-asan/tree, so the working tree's own module stays the release build.
ASAN_RT := $(shell gcc -print-file-name=libasan.so 2>/dev/null)
SAN_TESTS ?= tests/engine/test_corpus.py tests/engine/test_predicates_exact.py
test-sanitize: venv
	cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DPython_EXECUTABLE=$(PY) \
	      -Dnanobind_DIR=$$($(VPY) -m nanobind --cmake_dir) -DAPPEL_SANITIZE=ON >/dev/null
	cmake --build build-asan -j $(JOBS) --target appel_tests _appel
	cd build-asan && ctest --output-on-failure -j $(JOBS)
	rm -rf build-asan/tree && mkdir -p build-asan/tree
	cp -rs $(CURDIR)/AppelWorkbench $(CURDIR)/tests $(CURDIR)/pyproject.toml build-asan/tree/
	rm -f build-asan/tree/AppelWorkbench/_appel*.so && cp build-asan/_appel$(EXT) build-asan/tree/AppelWorkbench/
	cd build-asan/tree && LD_PRELOAD=$(ASAN_RT) ASAN_OPTIONS=detect_leaks=0:abort_on_error=1 \
	  UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 PYTHONDONTWRITEBYTECODE=1 \
	  $(CURDIR)/$(VPY) -m pytest -q -p no:cacheprovider $(SAN_TESTS)

# libFuzzer (clang): every tests/fuzz/fuzz_*.cpp for FUZZ_SECONDS in total from tests/fuzz/corpus.
FUZZ_SECONDS ?= 120
FUZZ_RUNS ?= 60000
fuzz:
	cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
	      -DAPPEL_FUZZ=ON -DAPPEL_PYTHON=OFF >/dev/null
	cmake --build build-fuzz -j $(JOBS) --target appel_fuzzers
	bash tests/fuzz/run.sh build-fuzz $(FUZZ_SECONDS) $(FUZZ_RUNS)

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

# Hidden lines against OpenCASCADE's exact and polygonal HLR, shadow outlines, scaling (bench/results/hlr.json).
bench-hlr: build
	$(PY) bench/bench_hlr.py

# The cost of re-meshing cylinder walls along their axis as the wall count grows (bench/results/walls.json).
bench-walls: build
	$(PY) bench/bench_walls.py

# The full OCCT comparison matrix (every model x view); make test runs one model.
test-hlr-full: build
	APPEL_HLR_FULL=1 $(VPY) -m pytest -q tests/freecad/test_hlr_occt.py

# Pen-path optimization against vpype linesort (bench/results/plot.json).
bench-plot: build bench-venv
	$(VPY) bench/bench_plot.py

clean:
	rm -rf $(BUILD) build-asan build-fuzz $(CORE) out

# The two commands of the README:
#   make demo  - create .venv, install exoctl into it, run the main job (lexos-force-position)
#   make test  - create/update .venv with the test extras, check lint and format, run the C++ and
#                Python test suites
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.build-deps
BUILD_DEPS = $$($(PY) -c "import tomllib; print(' '.join(tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires']))")

.PHONY: demo test install install-with-tests system-deps lint stubs cpp-test py-test wheel-test clean sanitize sanitize-system-deps

demo: install
	$(VENV)/bin/exoctl run lexos-force-position

test: install-with-tests lint cpp-test py-test

# Debian packages the tests need: GoogleTest for the C++ suite, Chromium to render report.html,
# zlib (the device protocol's CRC-32), rt-tests (cyclictest, the device benchmarks' floor),
# Mesa's EGL with its software renderer (exoctl render draws offscreen through EGL),
# clang-format (make lint; the tree is formatted by Debian 12's clang-format 14), toml++ (the
# examples/device_runner program reads exoctl's controller file) and stress-ng (BENCHMARKS.md's
# make test under load).
system-deps:
	@test -f /usr/include/gtest/gtest.h && command -v chromium > /dev/null && test -f /usr/include/zlib.h && test -f /usr/include/toml++/toml.h && \
	  command -v cyclictest > /dev/null && test -f /usr/share/glvnd/egl_vendor.d/50_mesa.json && \
	  command -v clang-format > /dev/null && command -v stress-ng > /dev/null || \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libgtest-dev chromium zlib1g-dev rt-tests libtomlplusplus-dev \
	    libegl1 libegl-mesa0 libgl1-mesa-dri clang-format stress-ng > /dev/null)

# --no-compile everywhere: pip would byte-compile every module of every package it installs (9,400
# files with the test extras, Ray's 2,700 among them: about 45 CPU s, BENCHMARKS.md "The test suite's
# cost"); Python compiles the few a run imports, once, when it first imports them, and keeps the
# bytecode in __pycache__. Hence no PYTHONDONTWRITEBYTECODE in make's commands: with it set (as it
# is in the shells of the machine BENCHMARKS.md was measured on), every process compiled every
# module it imported again, 1.8 of an exoctl process's 3.2 CPU s to start (BENCHMARKS.md, "Fourth
# pass").
PIP_INSTALL := $(PY) -m pip install --quiet --no-compile
unexport PYTHONDONTWRITEBYTECODE

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP_INSTALL) --upgrade pip
	$(PIP_INSTALL) $(BUILD_DEPS)
	touch $@

# Built without isolation against the venv's own pin, so the module links the pinocchio it runs with.
# One build folder (pyproject's build-dir) holds the core for the module and, for `make test`, the
# GoogleTest suite too: the core is compiled once. System packages first: the device library
# needs zlib's header.
install: system-deps $(STAMP)
	$(PIP_INSTALL) --no-build-isolation '.[test]'

install-with-tests: $(STAMP) system-deps
	$(PIP_INSTALL) --no-build-isolation --config-settings=cmake.define.EXOCTL_BUILD_TESTS=ON '.[test]'

# The house rules (pyproject's [tool.ruff], .clang-format) on every tracked file; ruff is pinned in
# the test extra, so a newer release cannot fail CI on its own. Then the types: the compiled
# modules' stubs (src/exoctl/*.pyi, nanobind's stubgen on the modules just built; `make stubs`
# rewrites them) must be current, and mypy (pyproject's [tool.mypy], pinned too) checks src/.
lint: install-with-tests
	$(VENV)/bin/ruff check --quiet .
	$(VENV)/bin/ruff format --check --quiet .
	git ls-files -z '*.cpp' '*.hpp' '*.c' | xargs -0 clang-format --dry-run -Werror
	rm -rf $(STUB_CHECK) && $(call stubgen,$(STUB_CHECK))
	@stale=$$(cd $(STUB_CHECK) && find . -name '*.pyi' | while read f; do cmp -s $$f $(CURDIR)/src/exoctl/$$f || echo $$f; done; \
	  cd $(CURDIR)/src/exoctl && find $(STUB_FILES) -name '*.pyi' | while read f; do test -f $(CURDIR)/$(STUB_CHECK)/$$f || echo $$f; done); \
	  test -z "$$stale" || { echo "src/exoctl: stubs not those of the modules built ($$stale): run make stubs"; exit 1; }
	$(VENV)/bin/mypy

# The stubs of the compiled modules, written by nanobind's stubgen (its version pinned in
# pyproject's build requirements) from the modules installed in the venv. _core's submodules
# (device, device.canopen, sim) make its stubs a package, src/exoctl/_core/.
STUB_CHECK := build/stubs
STUB_FILES := _core _devtools.pyi
stubgen = $(PY) -m nanobind.stubgen -q -r -m exoctl._core -m exoctl._devtools -O $(1)
stubs: install-with-tests
	rm -rf src/exoctl/_core && $(call stubgen,src/exoctl)

cpp-test: install-with-tests
	LD_LIBRARY_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)/lib" ctest --test-dir build/core/cpp --output-on-failure --no-tests=error

# Two workers (pytest-xdist), a test file per worker at a time: a file's module-scoped fixtures
# (a run, a Ray cluster) are built once, and its device sims and clusters use free ports.
py-test: install-with-tests
	$(PY) -m pytest -q -n 2 --dist loadfile

# The wheel alone: `pip wheel .`, installed into a fresh venv with nothing but the wheel (its
# dependencies from the index), used from a folder outside the source tree; then its video extra,
# and the run rendered. Run by .ci/run.
WHEEL_DIR := build/wheel
wheel-test: $(STAMP)
	rm -rf $(WHEEL_DIR) && mkdir -p $(WHEEL_DIR)/dist
	$(PY) -m pip wheel --quiet --no-deps --no-build-isolation --wheel-dir $(WHEEL_DIR)/dist .
	$(PYTHON) -m venv $(WHEEL_DIR)/venv
	$(WHEEL_DIR)/venv/bin/python -m pip install --quiet $(WHEEL_DIR)/dist/exoctl-*.whl
	cd $$(mktemp -d) && \
	  $(CURDIR)/$(WHEEL_DIR)/venv/bin/python -c "import exoctl, exoctl._core; assert exoctl.__file__.startswith('$(CURDIR)/$(WHEEL_DIR)/venv/'), exoctl.__file__" && \
	  $(CURDIR)/$(WHEEL_DIR)/venv/bin/exoctl scenarios && \
	  $(CURDIR)/$(WHEEL_DIR)/venv/bin/exoctl run lexos-reaching --set task.repetitions=1 --out run --quiet && \
	  test -f run/report.html && test -f run/log.h5 && \
	  $(CURDIR)/$(WHEEL_DIR)/venv/bin/python -m pip install --quiet "$$(ls $(CURDIR)/$(WHEEL_DIR)/dist/exoctl-*.whl)[video]" && \
	  $(CURDIR)/$(WHEEL_DIR)/venv/bin/exoctl render run --width 64 --height 48 --fps 5 && \
	  test -f run/video.webm && grep -q 'data:video/webm;base64,' run/report.html && rm -rf "$$PWD"

# The C++ tests and a short run of every fuzz target under ASan + UBSan (benchmarks/CMakeLists.txt);
# run by .ci/run after the README's test command (CI's time with it: BENCHMARKS.md, issue 17).
# libFuzzer comes with Debian's clang (libclang-rt-dev); pinocchio's CMake package asks for OpenMP,
# which clang finds in libomp-dev.
system-deps: sanitize-system-deps
sanitize-system-deps:
	@dpkg -s clang libclang-rt-dev libomp-dev > /dev/null 2>&1 || \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq clang libclang-rt-dev libomp-dev > /dev/null)

sanitize: $(STAMP) system-deps
	cmake -S benchmarks -B build/sanitize -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_PREFIX_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)" > build-sanitize.log || (cat build-sanitize.log; exit 1)
	cmake --build build/sanitize -j2
	LD_LIBRARY_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)/lib" ctest --test-dir build/sanitize --output-on-failure --no-tests=error

clean:
	rm -rf build $(VENV) build-sanitize.log runs

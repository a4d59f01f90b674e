# The two commands of the README:
#   make demo  - create .venv, install exoctl into it, run the main job (lexos-force-position)
#   make test  - create/update .venv with the test extras, run the C++ and Python test suites
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.build-deps
BUILD_DEPS = $$($(PY) -c "import tomllib; print(' '.join(tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires']))")

.PHONY: demo test install install-with-tests system-deps cpp-test py-test clean sanitize sanitize-system-deps

demo: install
	$(VENV)/bin/exoctl run lexos-force-position

test: install-with-tests cpp-test py-test

# Debian packages the tests need: GoogleTest for the C++ suite, Chromium to render report.html.
system-deps:
	@test -f /usr/include/gtest/gtest.h && command -v chromium > /dev/null || \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libgtest-dev chromium > /dev/null)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet $(BUILD_DEPS)
	touch $@

# Built without isolation against the venv's own pin, so the module links the pinocchio it runs with.
# One build folder (pyproject's build-dir) holds the core for the module and, for `make test`, the
# GoogleTest suite too: the core is compiled once.
install: $(STAMP)
	$(PY) -m pip install --quiet --no-build-isolation '.[test]'

install-with-tests: $(STAMP) system-deps
	$(PY) -m pip install --quiet --no-build-isolation --config-settings=cmake.define.EXOCTL_BUILD_TESTS=ON '.[test]'

cpp-test: install-with-tests
	LD_LIBRARY_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)/lib" ctest --test-dir build/core/cpp --output-on-failure

py-test: install-with-tests
	$(PY) -m pytest -q

# The C++ tests and a short run of every fuzz target under ASan + UBSan (benchmarks/CMakeLists.txt);
# .ci/run runs it after `make test`. libFuzzer comes with Debian's clang (libclang-rt-dev); pinocchio's
# CMake package asks for OpenMP, which clang finds in libomp-dev.
system-deps: sanitize-system-deps
sanitize-system-deps:
	@dpkg -s clang libclang-rt-dev libomp-dev > /dev/null 2>&1 || \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq clang libclang-rt-dev libomp-dev > /dev/null)

sanitize: $(STAMP) system-deps
	cmake -S benchmarks -B build/sanitize -DCMAKE_CXX_COMPILER=clang++ \
	  -DCMAKE_PREFIX_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)" > build-sanitize.log || (cat build-sanitize.log; exit 1)
	cmake --build build/sanitize -j2
	LD_LIBRARY_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)/lib" ctest --test-dir build/sanitize --output-on-failure

clean:
	rm -rf build $(VENV) build-sanitize.log runs

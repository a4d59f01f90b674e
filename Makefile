# The two commands of the README:
#   make demo  - create .venv, install exoctl into it, run the main job (lexos-force-position)
#   make test  - create/update .venv with the test extras, run the C++ and Python test suites
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.build-deps
BUILD_DEPS = $$($(PY) -c "import tomllib; print(' '.join(tomllib.load(open('pyproject.toml', 'rb'))['build-system']['requires']))")

.PHONY: demo test install system-deps cpp-test py-test clean

demo: install
	$(VENV)/bin/exoctl run lexos-force-position

test: install system-deps cpp-test py-test

# Debian packages the tests need: GoogleTest for the C++ suite, Chromium to render report.html,
# zlib (the device protocol's CRC-32) and rt-tests (cyclictest, the device benchmarks' floor).
system-deps:
	@test -f /usr/include/gtest/gtest.h && command -v chromium > /dev/null && test -f /usr/include/zlib.h && \
	  command -v cyclictest > /dev/null || \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libgtest-dev chromium zlib1g-dev rt-tests > /dev/null)

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet $(BUILD_DEPS)
	touch $@

# Built without isolation against the venv's own pin, so the module links the pinocchio it runs with.
install: system-deps $(STAMP)
	$(PY) -m pip install --quiet --no-build-isolation '.[test]'

cpp-test: $(STAMP) system-deps
	cmake -S cpp -B build/cpp -DCMAKE_BUILD_TYPE=Release -DEXOCTL_BUILD_TESTS=ON \
	  -DCMAKE_PREFIX_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)" > build-cpp.log || (cat build-cpp.log; exit 1)
	cmake --build build/cpp -j2
	LD_LIBRARY_PATH="$$($(PY) -m cmeel cmake 2>/dev/null)/lib" ctest --test-dir build/cpp --output-on-failure

py-test: install
	$(PY) -m pytest -q

clean:
	rm -rf build $(VENV) build-cpp.log runs

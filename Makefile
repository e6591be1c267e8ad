# One command each: the virtual environment is created and the package installed when missing.
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
STAMP   = $(VENV)/.installed

.PHONY: demo test test-fast bench clean clean-cache browser

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/linmotor reproduce all --out results/

# the report test needs headless Chromium: installed here when missing (as root), else explained
browser:
	@sh scripts/ensure_browser.sh

# every test, on every core (pytest-xdist; an idle worker takes tests queued for a busy one); the papers'
# reproduction runs meanwhile; the slowest tests by wall and by CPU time are listed (tests/conftest.py)
# the stored numbers are compared bit for bit: the same BLAS kernels and numpy loops on any x86-64
# with AVX2 (tests/conftest.py)
PIN := $(shell grep -qw avx2 /proc/cpuinfo 2>/dev/null && echo 'OPENBLAS_CORETYPE=Haswell NPY_DISABLE_CPU_FEATURES="X86_V4 AVX512_ICL AVX512_SPR"')

test: $(STAMP) browser
	$(PIN) $(PY) -m pytest -q -n auto --dist worksteal --durations=10 --cpu-durations=10

# the edit-and-test loop: the library's tests (tests/unit) without the ones marked slow
test-fast: $(STAMP)
	$(PIN) $(PY) -m pytest -q -n auto --dist worksteal tests/unit -m "not slow"

bench: $(STAMP)
	$(PY) benchmarks/bench_engine.py
	$(PY) benchmarks/bench_startup.py
	$(PY) benchmarks/bench_sweep.py
	$(PY) benchmarks/bench_deploy.py

clean: clean-cache
	rm -rf $(VENV) results build src/*.egg-info

# numba's caches (linmotor keys them on a digest of its compiled code: see docs/architecture.md)
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete

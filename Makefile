# wbc-bench: two commands on a fresh machine.
#   make demo   set up .venv (core) and run the main job on built-in defaults
#   make test   set up .venv (core + dev + rl extras) and run the test suite
PYTHON ?= python3
VENV   ?= .venv
PY      = $(VENV)/bin/python
PIP     = $(PY) -m pip -q --disable-pip-version-check

.PHONY: demo test test-all bench clean

# constraints.txt: the exact versions of the committed results (pyproject.toml has ranges)
$(VENV)/.core: pyproject.toml constraints.txt
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip
	$(PIP) install -c constraints.txt -e .
	touch $@

$(VENV)/.dev: $(VENV)/.core
	$(PIP) install -c constraints.txt -e ".[dev,rl,dm,robots]"
	touch $@

demo: $(VENV)/.core
	$(VENV)/bin/wbc-bench run wbc_bench/Stand-v0 --policy pd_hold --seconds 10 --force \
	    --video out/stand_pd_hold.mp4 --plot out/stand_pd_hold_com.png

test: $(VENV)/.dev
	$(PY) -m pytest -q -m "not slow"

test-all: $(VENV)/.dev
	$(PY) -m pytest -q

bench: $(VENV)/.dev
	@mkdir -p benchmarks/results
	@for b in bench_env bench_envs bench_controller bench_physics bench_qp bench_feasibility bench_noise bench_eval bench_rl; do \
	    echo "== benchmarks/$$b.py"; $(PY) benchmarks/$$b.py > benchmarks/results/$$b.json.part || exit 1; \
	    mv benchmarks/results/$$b.json.part benchmarks/results/$$b.json; cat benchmarks/results/$$b.json; done
	$(PY) scripts/performance_table.py

clean:
	rm -rf $(VENV) out .pytest_cache

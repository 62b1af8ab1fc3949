# Two entry points, each building its own virtual environment (.venv).
#   make run   - install and run the main job
#   make test  - install and run the whole test suite (make test-fast: the fast tier)
PYTHON ?= python3
VENV   ?= .venv
PIP    := $(VENV)/bin/pip
# torch is pinned to the CPU wheel: an unpinned torch pulls a multi-GB CUDA build.
TORCH  := torch==2.13.0

.PHONY: run test test-fast venv bench fuzz wheel-check rllib-check clean

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q $(TORCH)
	$(PIP) install -q -e '.[rl,scale,control,test]'
	touch $@

venv: $(VENV)/.installed

run: venv
	$(VENV)/bin/prox-env reproduce --out results --force

# pytest-xdist: TEST_WORKERS processes (the 2 cores CI has; TEST_WORKERS=0 runs in this
# process alone); --dist loadgroup keeps each xdist_group (the Ray tests, which share one
# Ray; the DOP853 tests, which share their references) on one worker
TEST_WORKERS ?= 2
XDIST := -n $(TEST_WORKERS) --dist loadgroup

test: venv
	$(VENV)/bin/python -m pytest -q $(XDIST)

# the fast tier: physics, env, baselines and CLI-validation tests; what is marked slow
# (trainings, campaigns, sweeps, examples, the docs' code, long reproductions) is skipped
test-fast: venv
	$(VENV)/bin/python -m pytest -q -m "not slow" $(XDIST)

bench: venv
	$(VENV)/bin/prox-env bench

# a large budget of the fuzzing the test suite runs small (tools/fuzz.py)
fuzz: venv
	$(VENV)/bin/python tools/fuzz.py --episodes 8000 --scenarios 2000 --files 1000

# the README's RLlib recipe, in a virtual environment of its own (.venv-rllib)
rllib-check:
	bash .ci/rllib_check.sh

# the pip route: build the wheel, install it outside the checkout, run the README's commands
wheel-check: venv
	bash .ci/wheel_check.sh

# the documentation site into build/site (mkdocs build --strict: any warning or broken
# link fails) and the docstring-coverage check of the public API (interrogate >= 95 %)
.PHONY: docs
$(VENV)/.docs-installed: $(VENV)/.installed pyproject.toml
	$(PIP) install -q -e '.[docs]'
	touch $@

docs: $(VENV)/.docs-installed
	$(VENV)/bin/interrogate prox_env baselines agents cli
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

clean:
	rm -rf $(VENV) .venv-rllib build *.egg-info

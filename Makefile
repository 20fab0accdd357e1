# The two set-up commands (README): `make demo` runs the main job, `make test` runs the tests.
# Both create the virtual environment on first use: torch==2.13.0 (CPU build) first, then the project.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl

.PHONY: demo test test-slow lint bench model figures leaderboard

$(STAMP): pyproject.toml setup.py nao_kick/controllers/wbosc_core.cpp nao_kick/controllers/wbosc_core.hpp nao_kick/controllers/kick_cycle.hpp
	@ldconfig -p | grep -q 'libEGL_mesa.so.0' || { command -v apt-get >/dev/null && \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri) \
		|| echo "warning: no EGL (Mesa) found; rendering tests will fail"; }
	@command -v g++ >/dev/null || { command -v apt-get >/dev/null && \
		(apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq g++) \
		|| echo "warning: no C++ compiler; the WBOSC runs its Python implementation"; }
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.13.0
	$(PY) -m pip install -q setuptools wheel pybind11 cmeel-eigen pin  # what the compiled WBOSC core builds with
	$(PY) -m pip install -q --no-build-isolation -e '.[all,dev]'
	touch $@

demo: $(STAMP)
	$(VENV)/bin/nao-kick eval --controller wbosc-cmm --episodes 10 --workers 2 --json out/eval.json

test: $(STAMP)
	$(PY) -m pytest -q

test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow

lint: $(STAMP)
	$(VENV)/bin/ruff check .

# every figure of the README's evaluation table (≈ 6–9 min on 2 cores), then the table itself and bench env
FIGURES := out/figures
figures: $(STAMP)
	$(VENV)/bin/nao-kick eval --controller wbosc-cmm --episodes 100 --seed 1000 --noise none --ball-obs oracle \
		--no-randomize --workers 2 --quiet --json $(FIGURES)/0-wbosc-cmm-none-oracle-nominal.json
	for c in stand keyframe wbosc-cp wbosc-cmm; do \
		$(VENV)/bin/nao-kick eval --controller $$c --episodes 100 --seed 1000 --workers 2 --quiet \
			--json $(FIGURES)/1-$$c-v1.json || exit 1; done
	$(VENV)/bin/nao-kick eval --controller wbosc-cmm --episodes 100 --seed 1000 --timing v6 --workers 2 --quiet \
		--json $(FIGURES)/2-wbosc-cmm-v1-v6.json
	$(VENV)/bin/nao-kick report $(FIGURES)/[0-9]-*.json | tee $(FIGURES)/table.md
	$(VENV)/bin/nao-kick bench env --json $(FIGURES)/bench_env.json

# the README's leaderboard tables and plots (≈ 20 min on 2 cores): standard and spl-best-kick with every entry,
# moving-ball and push with the kicks (stand never kicks, nor lifts a foot to be pushed); the runs resume if
# interrupted; the plots the README shows are copied to docs/leaderboard/
LEADERBOARD := out/leaderboard
leaderboard: $(STAMP)
	for p in standard spl-best-kick; do \
		$(VENV)/bin/nao-kick leaderboard --protocol $$p --workers 2 --quiet --out $(LEADERBOARD)/$$p || exit 1; done
	for p in moving-ball push; do $(VENV)/bin/nao-kick leaderboard --protocol $$p --entries keyframe,wbosc-cp,wbosc-cmm \
		--workers 2 --quiet --out $(LEADERBOARD)/$$p || exit 1; done
	mkdir -p docs/leaderboard
	cp $(LEADERBOARD)/standard/direction_error.png $(LEADERBOARD)/standard/success_vs_offset.png \
		$(LEADERBOARD)/spl-best-kick/spl_field.png docs/leaderboard/

bench: $(STAMP)
	$(VENV)/bin/nao-kick bench env --json out/bench_env.json
	$(VENV)/bin/nao-kick bench timestep --json out/bench_timestep.json
	$(VENV)/bin/nao-kick bench vision --json out/bench_vision.json
	$(VENV)/bin/nao-kick bench interfaces --json out/bench_interfaces.json
	$(VENV)/bin/nao-kick bench wbosc --json out/bench_wbosc.json
	$(VENV)/bin/nao-kick bench runtime --json out/bench_runtime.json
	$(VENV)/bin/nao-kick bench kick-range --json out/bench_kick_range.json
	$(VENV)/bin/nao-kick bench latency --workers 2 --json out/bench_latency.json

model: $(STAMP)
	$(VENV)/bin/nao-kick model

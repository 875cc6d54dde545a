# Make targets of the kit. Each one calls `python -m paper_repro <command>`, so a user without
# make can run the same commands (`python -m paper_repro --help` lists them).
#
# Every target that needs the virtual environment depends on $(VENV_STAMP), so on a fresh
# clone `make test` or `make reproduce` works as the first command: it builds .venv first.
#
# To add a target, add one rule (the `## text` is what `make help` shows):
#   table-ll: $(VENV_STAMP) ## Table: low-level policy on 20 random goals
#   	$(PY) -m paper_repro table-ll $(W) $(ARGS)
# and add its name to .PHONY.

.DEFAULT_GOAL := help
SHELL := /bin/bash

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
VENV_STAMP := $(VENV)/.installed
# Optional: a PyTorch wheel index to install torch from first, e.g.
#   make setup TORCH_INDEX=https://download.pytorch.org/whl/cpu    (small CPU build on Linux)
#   make setup TORCH_INDEX=https://download.pytorch.org/whl/cu128  (a chosen CUDA build)
# Unset (the default), nothing but the normal package index is contacted.
TORCH_INDEX ?=
# Extra arguments for a kit command, e.g. `make bench ARGS=render-84x84`.
ARGS ?=
# Worker processes for the evaluations' episodes, e.g. `make reproduce WORKERS=1` (serial);
# unset: one per core. Records are the same for any number.
WORKERS ?=
W := $(if $(strip $(WORKERS)),--workers $(WORKERS))
SMOKE := PAPER_REPRO_SCALE=smoke

.PHONY: help setup test reproduce reproduce-check notebooks bench info train-ll table-ll table-trajectory demos teleop teleop-screenshot expert-success pretrain-encoder train-hl ship-hl table-tests table-noise table-fog table-currents train-hl-vehicle table-vehicles train-hl-smooth table-smoothness train-hl-randomised table-generalisation table-colours table-seed-ensembles train-hl-clearance table-clearance train-hl-interventions train-hl-clearance-interventions train-hl-wide-interventions train-hl-interventions-in-demos table-interventions table-intervention-ensembles table-ensemble-sizes table-ensemble-draws table-sticky-ensembles figures readme sweep sweep-report train-all reproduce-from-scratch lock clean distclean

help: ## List the targets
	@echo "Usage: make <target>   (scale: PAPER_REPRO_SCALE=smoke|paper, default paper)"
	@grep -E '^[a-zA-Z0-9_-]+:.*## ' $(MAKEFILE_LIST) | \
		awk 'BEGIN {FS = ":.*## "}; {printf "  %-18s %s\n", $$1, $$2}'

# The virtual environment: created once, reinstalled when the dependency pins change.
$(VENV_STAMP): pyproject.toml constraints.txt
	@$(PYTHON) -c 'import sys; sys.exit(sys.version_info < (3, 11))' || \
		{ echo "error: Python >= 3.11 needed; run e.g. make setup PYTHON=python3.11"; exit 1; }
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
# With TORCH_INDEX: torch alone from that index; its dependencies come from PyPI next.
ifneq ($(strip $(TORCH_INDEX)),)
	$(PY) -m pip install -c constraints.txt --no-deps --index-url $(TORCH_INDEX) torch
endif
	$(PY) -m pip install -c constraints.txt -e '.[dev]'
	touch $@

setup: $(VENV_STAMP) ## Create .venv, install the kit with its dev extra, check headless rendering
	$(PY) -m paper_repro check-render

test: $(VENV_STAMP) ## Unit tests and every notebook, at smoke scale
	$(SMOKE) $(PY) -m pytest tests notebooks --nbval-lax --nbval-current-env $(ARGS)

reproduce: $(VENV_STAMP) ## Regenerate every table and figure built so far (the main job)
	$(PY) -m paper_repro reproduce $(W) $(ARGS)

reproduce-check: $(VENV_STAMP) ## Rerun the evaluations; every table cell vs the committed one (counts: 95 % interval, numbers: 1 %)
	$(PY) -m paper_repro reproduce-check $(W) $(ARGS)

notebooks: $(VENV_STAMP) ## Execute every notebook (paper scale by default) to HTML in build/notebooks/, check each page in headless Chromium (+ a screenshot), time them into notebooks/README.md
	$(PY) -m paper_repro notebooks $(ARGS)

train-ll: $(VENV_STAMP) ## Train the low-level SAC+HER policy and ship it (ARGS="--resume" continues)
	$(PY) -m paper_repro train-ll $(ARGS)

table-ll: $(VENV_STAMP) ## Table: the shipped low-level policy on 20 random goals (paper: 20/20)
	$(PY) -m paper_repro table-ll $(W) $(ARGS)

table-trajectory: $(VENV_STAMP) ## Table: trajectory lengths, RRT* + PD and PF + PD vs ours (ARGS=--record: .rrd)
	$(PY) -m paper_repro table-trajectory $(W) $(ARGS)

bench: $(VENV_STAMP) ## Print benchmark figures (also build/benchmarks.json)
	$(PY) -m paper_repro bench $(ARGS)

demos: $(VENV_STAMP) ## Record the expert demonstrations (80; resumable) into data/demos/
	$(PY) -m paper_repro demos $(ARGS)

teleop: $(VENV_STAMP) ## Serve the human demo tool at http://127.0.0.1:8866; episodes go to data/demos/human_demos/
	$(PY) -m paper_repro teleop $(ARGS)

teleop-screenshot: $(VENV_STAMP) ## Screenshot of the served demo tool in headless Chromium (figures/demo_tool_browser.png)
	$(PY) -m paper_repro teleop-screenshot $(ARGS)

expert-success: $(VENV_STAMP) ## Table: the scripted expert's success rate on the training goal areas
	$(PY) -m paper_repro expert-success $(W) $(ARGS)

pretrain-encoder: $(VENV_STAMP) ## Pretrain the HL camera/sonar ResNet-10 trunks on simulator imagery (~20 min)
	$(PY) -m paper_repro pretrain-encoder $(ARGS)

train-hl: $(VENV_STAMP) ## Train the HL RLPD policy; a finished run ships it (ARGS="--demos human|expert|mixed"; resumes, "--fresh" restarts; "--mode actor_learner": an actor process beside the learner, as in SERL; "--smoothness W": CAPS' smoothness term, off by default)
	$(PY) -m paper_repro train-hl $(ARGS)

ship-hl: $(VENV_STAMP) ## Ship a train-hl run's best policy to data/checkpoints/hl_rlpd (atomic; ARGS="--run-name NAME")
	$(PY) -m paper_repro ship-hl $(ARGS)

table-tests: $(VENV_STAMP) ## Table: HL success rates, seen and unseen goal areas (paper beside ours)
	$(PY) -m paper_repro table-tests $(W) $(ARGS)

table-noise: $(VENV_STAMP) ## Tables: the paper's sensor-noise preset and HL success rates under it
	$(PY) -m paper_repro table-noise $(W) $(ARGS)

table-fog: $(VENV_STAMP) ## Table: HL success rates in fog 0.1 with noise on all sensors but the sonar
	$(PY) -m paper_repro table-fog $(W) $(ARGS)

train-hl-smooth: $(VENV_STAMP) ## Beyond SERL: train-hl with CAPS' smoothness term, shipped to data/checkpoints/hl_rlpd_smooth (~20 min; ARGS="--seed K": RLPD seed K, a row of its own; --fresh)
	$(PY) -m paper_repro train-hl-smooth $(ARGS)

table-smoothness: $(VENV_STAMP) ## Table: the paper's HL beside the smoothness variant (trajectory lengths, heading weave, success rates)
	$(PY) -m paper_repro table-smoothness $(W) $(ARGS)

table-currents: $(VENV_STAMP) ## Table: HL success rates in 0.2 and 0.5 m/s cross-currents (beyond the paper)
	$(PY) -m paper_repro table-currents $(W) $(ARGS)

train-hl-vehicle: $(VENV_STAMP) ## The HL pipeline on the other vehicle preset, for table-vehicles' HL rows (ARGS="--dynamics holoocean")
	$(PY) -m paper_repro train-hl-vehicle $(ARGS)

# Distinct training layouts for train-hl-randomised: 0 = unlimited (the shipped policy); 1 and 16 for the curve.
LAYOUTS ?= 0

train-hl-randomised: $(VENV_STAMP) ## The HL pipeline on randomised layouts, shipped beside the paper's (LAYOUTS=0|1|16; ARGS=--plus-training mixes the paper's scene in, ARGS=--boxes stretches the cubes into boxes, ARGS=--capsule adds the lying capsule, ARGS=--colours paints every obstacle a random colour, ARGS="--colours --plus-training" mixes the paper's scene into those, ARGS="--colours --plus-training --recoloured-training" mixes it in repainted each episode, ARGS="--colours --gaps" adds a goal area between two obstacles; resumes)
	$(PY) -m paper_repro train-hl-randomised --layouts $(LAYOUTS) $(ARGS)

table-generalisation: $(VENV_STAMP) ## Table: the HL policies (paper, randomised, randomised + paper scene, randomised boxes + cones, randomised + capsule) on the paper's areas, occluded areas and held-out layouts (+ the curve)
	$(PY) -m paper_repro table-generalisation $(W) $(ARGS)

table-colours: $(VENV_STAMP) ## Table: shape or colour? the randomised policy and its colour-randomised twins (the capsule painted orange, every obstacle a random colour; sets (a)-(c) of table-generalisation)
	$(PY) -m paper_repro table-colours $(W) $(ARGS)

table-seed-ensembles: $(VENV_STAMP) ## Table: each randomised pipeline's RLPD seeds, three at a time, flown as one policy (the medoid of their subgoals) on issue 16's targets, beside the members' own records
	$(PY) -m paper_repro table-seed-ensembles $(W) $(ARGS)

train-hl-clearance: $(VENV_STAMP) ## The colour twin with clearance shaping in its RLPD reward (charged for passing nearer than the expert's 1 m), shipped beside it (ARGS="--seed K"; resumes)
	$(PY) -m paper_repro train-hl-clearance $(ARGS)

table-clearance: $(VENV_STAMP) ## Table: the clearance-shaped colour twin's RLPD seeds beside the colour twin's on issue 16's targets, with their closest passes
	$(PY) -m paper_repro table-clearance $(W) $(ARGS)

train-hl-interventions: $(VENV_STAMP) ## The colour twin trained with expert interventions (the expert takes over before a close pass; the refused subgoal costs a collision), shipped beside it (ARGS="--seed K"; resumes)
	$(PY) -m paper_repro train-hl-interventions $(ARGS)

train-hl-clearance-interventions: $(VENV_STAMP) ## The colour twin trained with both clearance shaping and expert interventions, shipped beside it (ARGS="--seed K"; resumes)
	$(PY) -m paper_repro train-hl-clearance-interventions $(ARGS)

train-hl-wide-interventions: $(VENV_STAMP) ## The intervention-trained colour twin with the expert taking over from 0.8 m instead of 0.6 m, shipped beside it (ARGS="--seed K"; resumes)
	$(PY) -m paper_repro train-hl-wide-interventions $(ARGS)

train-hl-interventions-in-demos: $(VENV_STAMP) ## The intervention-trained colour twin with the expert's steps also in the demos' half of each batch (HIL-SERL), shipped beside it (ARGS="--seed K"; resumes)
	$(PY) -m paper_repro train-hl-interventions-in-demos $(ARGS)

table-interventions: $(VENV_STAMP) ## Table: the intervention-trained colour twin's RLPD seeds (without and with clearance shaping, and with a 0.8 m trigger) beside the colour twin's and the clearance-shaped twin's on issue 16's targets
	$(PY) -m paper_repro table-interventions $(W) $(ARGS)

table-intervention-ensembles: $(VENV_STAMP) ## Table: each intervention pipeline's RLPD seeds, three at a time, flown as one policy (the medoid of their subgoals) on issue 16's targets, beside the members' own records
	$(PY) -m paper_repro table-intervention-ensembles $(W) $(ARGS)

table-ensemble-sizes: $(VENV_STAMP) ## Table: every RLPD seed of each intervention pipeline flown as one committee, against the same seeds alone and three at a time, on issue 16's targets
	$(PY) -m paper_repro table-ensemble-sizes $(W) $(ARGS)

table-ensemble-draws: $(VENV_STAMP) ## Table: more groups of three intervention-trained seeds, drawn at random, flown as one policy (the medoid): how many groups of three meet issue 16's targets
	$(PY) -m paper_repro table-ensemble-draws $(W) $(ARGS)

table-sticky-ensembles: $(VENV_STAMP) ## Table: the intervention pipelines' ensembles flown by the sticky medoid (the member flown keeps flying while it stays in the committee's central half), beside the medoid's records
	$(PY) -m paper_repro table-sticky-ensembles $(W) $(ARGS)

table-vehicles: $(VENV_STAMP) ## Table: the "fossen" and "holoocean" vehicle presets side by side (response, LL, tracking)
	$(PY) -m paper_repro table-vehicles $(W) $(ARGS)

figures: $(VENV_STAMP) ## Redraw every figure from the simulator and data/results (no re-evaluation)
	$(PY) -m paper_repro figures $(ARGS)

readme: $(VENV_STAMP) ## Rewrite the README's generated results section from figures/
	$(PY) -m paper_repro readme $(ARGS)

sweep: $(VENV_STAMP) ## Train + evaluate N seeds of LL and HL on Ray (ARGS="--n 5 --kinds ll hl"; RAY_ADDRESS: a cluster; resumes)
	$(PY) -m paper_repro sweep $(ARGS)

sweep-report: $(VENV_STAMP) ## Tables over seeds and the claim table (figures/table_claims.md) from data/results/sweep
	$(PY) -m paper_repro sweep-report $(ARGS)

# From scratch: retrain LL, record demos with it (--overwrite: a new LL needs new demos),
# pretrain the encoder, train HL from a fresh run; then evaluate. Hours on a 2-core CPU.
train-all: $(VENV_STAMP) ## Retrain everything: LL, demos, encoder, HL (hours on a CPU)
	$(PY) -m paper_repro train-ll
	$(PY) -m paper_repro demos --overwrite
	$(PY) -m paper_repro pretrain-encoder
	$(PY) -m paper_repro train-hl --fresh

reproduce-from-scratch: train-all ## train-all, then make reproduce
	$(PY) -m paper_repro reproduce $(W)

info: $(VENV_STAMP) ## Print versions, the scale, MUJOCO_GL and output paths
	$(PY) -m paper_repro info $(ARGS)

lock: $(VENV_STAMP) ## Rewrite constraints.txt from the installed venv
	{ grep '^#' constraints.txt; \
	  $(PY) -m pip freeze --exclude-editable | grep -v '^#' | \
	  sed -E 's/^([A-Za-z0-9_.-]+==[^+]+)\+.*/\1/'; } > constraints.txt.new
	mv constraints.txt.new constraints.txt

clean: ## Remove build outputs and caches (keeps .venv, data/ and figures/)
	rm -rf build .pytest_cache *.egg-info
	find . -path ./$(VENV) -prune -o \( -name __pycache__ -o -name .ipynb_checkpoints \) \
		-type d -print -exec rm -rf {} +

distclean: clean ## Also remove the virtual environment
	rm -rf $(VENV)

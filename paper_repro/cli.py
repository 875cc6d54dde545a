"""``python -m paper_repro <command>``: the one entry point; every make target calls it.

Commands live in a registry, ``COMMANDS``: name -> :class:`Command` ("module:function", help,
options). A command's module is imported only when that command runs, so ``--help`` is fast
and imports neither torch nor jax. The function is called with its declared options as keyword
arguments (a command without options is called bare), so a notebook can call the same function.

Conventions for command functions:
  * success: return normally (the return value is ignored);
  * expected failure: ``raise SystemExit("one line saying what failed and how to fix it")``;
  * a bad setting: ``ConfigError`` (from ``paper_repro.config``) is printed as one line, exit 2;
  * a missing or corrupt input file: ``DataError`` (``paper_repro.validate``), likewise.

The scale (``PAPER_REPRO_SCALE``) and every option are checked before the command starts, so a
bad one fails before any work or write; counts and budgets are typed :func:`positive_int` /
:func:`positive_float`.

To add a command, add one line to ``COMMANDS``, for example::

    "reproduce-check": Command(
        "paper_repro.experiments.reproduce_check:main",
        "rerun the evaluations into build/reproduce-check and judge every cell against the committed tables",
        (option("steps", nargs="*", metavar="STEP", help="table steps to rerun (default: all of them)"),),
    ),
    "train-ll": Command("paper_repro.agents.low_level:train", "train the LL SAC+HER policy"),

and, for a make target, one rule in the Makefile calling ``$(PY) -m paper_repro train-ll``.
Each step of ``make reproduce`` (``experiments/reproduce.py``, ``STEPS``) is a command too,
without a line here.
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from paper_repro import __version__, targets
from paper_repro import config
from paper_repro.config import LL_CONTROLLERS, NOISE_PRESETS, ConfigError
from paper_repro.validate import DataError


def _whole_number(text: str, low: int, high: int | None = None) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least {low}")
    if high is not None and value > high:
        raise argparse.ArgumentTypeError(f"{text!r} must be at most {high}")
    return value


def worker_count(text: str) -> int:
    """An ``argparse`` type: worker processes, a whole number in [1, ``parallel.MAX_WORKERS``]."""
    from paper_repro.experiments.parallel import MAX_WORKERS

    return _whole_number(text, 1, MAX_WORKERS)


def positive_int(text: str) -> int:
    """An ``argparse`` type: a whole number >= 1 (episodes, steps, frames)."""
    return _whole_number(text, 1)


def non_negative_int(text: str) -> int:
    """An ``argparse`` type: a whole number >= 0 (seeds)."""
    return _whole_number(text, 0)


def positive_float(text: str) -> float:
    """An ``argparse`` type: a finite number > 0 (minutes)."""
    return _finite_number(text, "> 0", lambda value: value > 0)


def non_negative_float(text: str) -> float:
    """An ``argparse`` type: a finite number >= 0 (loss weights)."""
    return _finite_number(text, ">= 0", lambda value: value >= 0)


def _finite_number(text: str, allowed: str, admits: Callable[[float], bool]) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not admits(value) or value == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number {allowed}")
    return value


def option(*flags: str, **kwargs: Any) -> tuple[tuple[str, ...], dict[str, Any]]:
    """One command-line option, given exactly as to ``argparse.add_argument``."""
    return flags, kwargs


def workers_option() -> tuple[tuple[str, ...], dict[str, Any]]:
    """``--workers N``: processes an evaluation runs its episodes in (records do not depend on N)."""
    return option("--workers", type=worker_count, default=None, metavar="N",
                  help="worker processes for the episodes (default: one per core; 1: serial, in this process); "
                       "the records are the same for any N")


@dataclass(frozen=True)
class Command:
    """A kit command: which function runs it, one line of help, and its options."""

    target: str  # "package.module:function"
    help: str
    options: tuple[tuple[tuple[str, ...], dict[str, Any]], ...] = field(default=())
    issue: int | None = None  # the issue that builds it, while it may not exist yet


COMMANDS: dict[str, Command] = {
    "info": Command(
        "paper_repro.info:main",
        "print versions, the scale, MUJOCO_GL and where outputs go",
        (option("--devices", action="store_true",
                help="also import torch and jax and list the devices they see (slower)"),),
    ),
    "check-render": Command(
        "paper_repro.rendering:main",
        "render one offscreen MuJoCo frame; on failure name the system package to install",
    ),
    "bench": Command(
        "paper_repro.benchmarks:main",
        "run the benchmarks, print their figures, write build/benchmarks.json and the scaling curves "
        "(figures/bench_*.png, bench_scaling.json)",
        (option("names", nargs="*", metavar="NAME",
                help="benchmarks to run (default: all); see paper_repro/benchmarks.py"),),
    ),
    "notebooks": Command(
        "paper_repro.notebooks:execute_all",
        "execute every notebook at the current scale into build/notebooks/ (+ HTML, timings, browser check)",
        (option("names", nargs="*", metavar="NOTEBOOK",
                help="notebook file names or stems (default: all in notebooks/)"),
         option("--timeout", type=positive_int, default=3600, help="seconds per cell (default 3600)"),
         option("--no-browser-check", dest="browser_check", action="store_false",
                help="skip opening the HTML pages in headless Chromium")),
    ),
    "strip-notebooks": Command(
        "paper_repro.notebooks:strip_all",
        "remove outputs and execution counts from notebooks/*.ipynb (in place)",
        (option("--check", action="store_true",
                help="change nothing; fail if any notebook has outputs"),),
    ),
    "reproduce": Command(
        "paper_repro.experiments.reproduce:main",
        "regenerate every table and figure that is built so far, in order",
        (option("steps", nargs="*", metavar="STEP", help="steps to run (default: all)"), workers_option()),
    ),
    "reproduce-check": Command(
        "paper_repro.experiments.reproduce_check:main",
        "rerun the evaluations into build/reproduce-check and judge every cell against the committed tables",
        (option("steps", nargs="*", metavar="STEP", help="table steps to rerun (default: all of them)"),
         workers_option()),
    ),
    "train-ll": Command(
        "paper_repro.agents.low_level.train:cli",
        "train the low-level SAC+HER policy from scratch (or --resume) and ship it to data/checkpoints/ll_sac_her",
        (option("--steps", type=positive_int, default=None, help="env-step budget (default: the config's, 150000 at paper scale)"),
         option("--seed", type=non_negative_int, default=None, help="training seed (default 1)"),
         option("--resume", action="store_true", help="continue the run from its last checkpoint"),
         option("--run-name", default=None, help="run folder under data/runs (default LowLevel-v0__sac_her__seed<seed>)"),
         option("--out", default=None, help="where to ship the best policy (default data/checkpoints/ll_sac_her, "
                                            "or ll_sac_her_<preset> for --dynamics; smoke scale: <run>/export)"),
         option("--dynamics", choices=config.DYNAMICS_PRESETS, default=None,
                help="vehicle preset to train on (default fossen; sim/vehicle.py)")),
    ),
    "demos": Command(
        "paper_repro.experiments.demos:record",
        "record the scripted expert's demonstrations (paper: 80; resumable) + their figures",
        (option("--n", type=positive_int, default=None, help="number of demos (default: 80, smoke: 4)"),
         option("--seed", type=non_negative_int, default=None, help="recording seed (default 0)"),
         option("--out", default=None, help="dataset folder (default data/demos/expert_demos)"),
         option("--controller", choices=LL_CONTROLLERS, default=None,
                help="LL controller executing the subgoals (default: the learned one when shipped)"),
         option("--overwrite", action="store_true", help="discard demos already in the folder")),
    ),
    "teleop": Command(
        "paper_repro.demos.server:main",
        "serve the human demonstration tool on localhost (Voila); each episode is saved as it ends",
        (option("--port", type=int, default=8866, help="port on 127.0.0.1 (default 8866)"),
         option("--fog", type=float, default=0.03, help="fog density (default 0.03, the training conditions)"),
         option("--noise", default="none", help=f"sensor-noise preset, one of {', '.join(NOISE_PRESETS)} (default none)"),
         option("--out", default=None, metavar="PATH",
                help="dataset folder for the demos (default data/demos/human_demos)"),
         option("--controller", choices=LL_CONTROLLERS, default="default",
                help="LL controller executing the subgoals (default: the learned one when shipped)"),
         option("--max-steps", type=int, default=None, help="HL steps per episode (default 100)")),
    ),
    "teleop-screenshot": Command(
        "paper_repro.demos.browser_figure:main",
        "screenshot of the served demonstration tool in headless Chromium (figures/demo_tool_browser.png)",
        (option("--controller", choices=LL_CONTROLLERS, default="default",
                help="LL controller (default: the learned one when shipped)"),
         option("--port", type=int, default=None, help="port (default: a free one)")),
    ),
    "table-trajectory": Command(
        "paper_repro.experiments.table_trajectory:run",
        "trajectory lengths: RRT* + PD waypoint follower and PF + PD vs ours, paper beside ours",
        (option("--record", action="store_true",
                help="also save a rerun recording of one RRT* execution per goal (build/recordings/)"),
         workers_option()),
    ),
    "pretrain-encoder": Command(
        "paper_repro.agents.high_level.pretrain:main",
        "pretrain the HL camera and sonar ResNet-10 trunks on simulator imagery (pretext task, ~20 min)",
        (option("--frames", type=positive_int, default=None, help="pretext frames (default 3000, smoke 12)"),
         option("--epochs", type=positive_int, default=None, help="epochs (default 3, smoke 1)"),
         option("--scenes", default="training", metavar="training|randomised|randomised_N",
                help="scenes of the frames besides open water: the paper's (default; its trunk) or randomised "
                     "layouts (written to data/checkpoints/encoder_<scenes>/)")),
    ),
    "train-hl-randomised": Command(
        "paper_repro.experiments.randomised_hl:run",
        "the HL pipeline (demos, trunk pretraining, RLPD, ship) on randomised layouts, shipped to "
        "data/checkpoints/hl_rlpd_randomised[_N] beside the paper's (resumes)",
        (option("--layouts", type=non_negative_int, default=0,
                help="distinct training layouts, seeds 0..N-1 (default 0: unlimited); 1, 16 and 0 make the curve"),
         option("--fresh", action="store_true", help="discard these layouts' demos and run and start over"),
         option("--fresh-trunk", action="store_true",
                help="also pretrain the trunk again (its frames do not depend on the demos)"),
         option("--plus-training", action="store_true",
                help="mix the paper's scene into unlimited layouts (a quarter of the episodes, its seen areas, "
                     "the paper's demos too): data/checkpoints/hl_rlpd_randomised_plus_training; with --colours, into the "
                     "colour-randomised layouts: data/checkpoints/hl_rlpd_randomised_colours_plus_training"),
         option("--boxes", action="store_true",
                help="train on unlimited layouts of boxes (stretched cubes, up to the cylinder's length) and "
                     "cones, from their own demos and the unlimited layouts' trunk: "
                     "data/checkpoints/hl_rlpd_randomised_boxes"),
         option("--capsule", action="store_true",
                help="train on unlimited layouts that also hold the lying capsule (benchmark (c)'s family, its "
                     "training seeds), from their own demos and the unlimited layouts' trunk: "
                     "data/checkpoints/hl_rlpd_randomised_capsule"),
         option("--colours", action="store_true",
                help="train on the unlimited layouts with every obstacle in a random colour, from their own demos "
                     "and a trunk pretrained on their imagery: data/checkpoints/hl_rlpd_randomised_colours"),
         option("--recoloured-training", action="store_true",
                help="with --colours --plus-training: the paper's scene mixed in is repainted in random colours "
                     "each episode, and the paper's demos are recorded so: "
                     "data/checkpoints/hl_rlpd_randomised_colours_plus_recoloured_training"),
         option("--gaps", action="store_true",
                help="with --colours: the colour layouts with a third goal area in the gap between two obstacles, "
                     "from their own demos and the colours' trunk: data/checkpoints/hl_rlpd_randomised_colours_gaps"),
         option("--seed", type=non_negative_int, default=0,
                help="RLPD seed (default 0, the shipped run); K >= 1 trains again into ..._seed<K>, on seed 0's "
                     "demos and trunk, for table-generalisation's spread over seeds")),
    ),
    "train-hl-clearance": Command(
        "paper_repro.experiments.clearance_hl:run",
        "beyond the paper: the colour twin (train-hl-randomised --colours) with clearance shaping in its RLPD reward "
        "(charged for passing nearer than the expert's 1 m), shipped to data/checkpoints/"
        "hl_rlpd_randomised_colours_clearance, for table-clearance (resumes)",
        (option("--fresh", action="store_true", help="discard the run and start over (the twin's demos and trunk stay)"),
         option("--seed", type=non_negative_int, default=0,
                help="RLPD seed (default 0); K >= 1 ships to ..._clearance_seed<K>, on the same demos and trunk")),
    ),
    "train-hl-interventions": Command(
        "paper_repro.experiments.interventions_hl:run",
        "beyond the paper: the colour twin (train-hl-randomised --colours) trained with expert interventions (the "
        "scripted expert takes over before a subgoal passes nearer than 0.6 m to an obstacle; the refused subgoal is "
        "charged as a collision), shipped to data/checkpoints/hl_rlpd_randomised_colours_interventions (resumes)",
        (option("--fresh", action="store_true", help="discard the run and start over (the twin's demos and trunk stay)"),
         option("--seed", type=non_negative_int, default=0,
                help="RLPD seed (default 0); K >= 1 ships to ..._interventions_seed<K>, on the same demos and trunk")),
    ),
    "train-hl-clearance-interventions": Command(
        "paper_repro.experiments.clearance_interventions_hl:run",
        "beyond the paper: the colour twin (train-hl-randomised --colours) trained with both clearance shaping "
        "(train-hl-clearance's reward) and expert interventions (train-hl-interventions' take-overs), shipped to "
        "data/checkpoints/hl_rlpd_randomised_colours_clearance_interventions, for table-interventions (resumes)",
        (option("--fresh", action="store_true", help="discard the run and start over (the twin's demos and trunk stay)"),
         option("--seed", type=non_negative_int, default=0,
                help="RLPD seed (default 0); K >= 1 ships to ..._clearance_interventions_seed<K>, on the same demos "
                     "and trunk")),
    ),
    "train-hl-wide-interventions": Command(
        "paper_repro.experiments.wide_interventions_hl:run",
        "beyond the paper: train-hl-interventions with a wider take-over margin (the expert takes over before a "
        "subgoal passes nearer than 0.8 m to an obstacle, not 0.6 m), shipped to "
        "data/checkpoints/hl_rlpd_randomised_colours_wide_interventions, for table-interventions (resumes)",
        (option("--fresh", action="store_true", help="discard the run and start over (the twin's demos and trunk stay)"),
         option("--seed", type=non_negative_int, default=0,
                help="RLPD seed (default 0); K >= 1 ships to ..._wide_interventions_seed<K>, on the same demos and "
                     "trunk")),
    ),
    "train-hl-interventions-in-demos": Command(
        "paper_repro.experiments.interventions_in_demos_hl:run",
        "beyond the paper: train-hl-interventions with the expert's flown steps also in the demos' half of every "
        "update batch (HIL-SERL), shipped to data/checkpoints/hl_rlpd_randomised_colours_interventions_in_demos, "
        "for table-interventions (resumes)",
        (option("--fresh", action="store_true", help="discard the run and start over (the twin's demos and trunk stay)"),
         option("--seed", type=non_negative_int, default=0,
                help="RLPD seed (default 0); K >= 1 ships to ..._interventions_in_demos_seed<K>, on the same demos "
                     "and trunk")),
    ),
    "train-hl-smooth": Command(
        "paper_repro.experiments.smooth_hl:run",
        "beyond SERL: train-hl with CAPS' smoothness term in the actor's loss, shipped beside the paper's policy to "
        "data/checkpoints/hl_rlpd_smooth, for table-smoothness (~20 min)",
        (option("--fresh", action="store_true", help="discard the run and start over"),
         option("--seed", type=non_negative_int, default=0,
                help="RLPD seed (default 0, train-hl's); another seed ships to data/checkpoints/hl_rlpd_smooth_seed<K>")),
    ),
    "table-smoothness": Command(
        "paper_repro.experiments.table_smoothness:run",
        "the paper's HL beside the smoothness variant: trajectory lengths against RRT* + PD, heading weave, "
        "success rates (issue 13)",
        (workers_option(),),
    ),
    "train-hl-vehicle": Command(
        "paper_repro.experiments.vehicle_hl:run",
        "the HL pipeline (demos, RLPD, ship) on another vehicle preset, for table-vehicles' HL rows (~20 min)",
        (option("--dynamics", choices=tuple(d for d in config.DYNAMICS_PRESETS if d != config.SimConfig().dynamics),
                default="holoocean", help="the vehicle preset (the default preset's HL is train-hl's)"),
         option("--fresh", action="store_true", help="discard the preset's demos and run and start over")),
    ),
    "train-hl": Command(
        "paper_repro.agents.high_level.train:main",
        "train the HL RLPD policy from the demos (resumes); a finished paper-scale run ships it to data/checkpoints/hl_rlpd",
        (option("--fresh", action="store_true", help="discard the run's checkpoints and start over"),
         option("--encoder-weights", default=None, metavar="PATH",
                help="SERL's ImageNet ResNet-10 parameters (resnet10_params.pkl) instead of the kit's trunk"),
         option("--demos", default=None, metavar="expert|human|mixed|PATH",
                help="demos to learn from: the expert's (default), people's (make teleop), both, or a folder"),
         option("--record", action="store_true", help="rerun recordings of evaluation episodes (build/recordings/)"),
         option("--max-minutes", type=positive_float, default=None, help="wall-clock budget (default 120)"),
         option("--mode", choices=config.HL_TRAIN_MODES, default=None,
                help="sequential (default): env steps and updates take turns; actor_learner: SERL's split, an "
                     "actor process steps the env while the learner updates"),
         option("--run-name", default=None, help="run folder under data/runs (default hl_rlpd)"),
         option("--no-ship", action="store_true",
                help="leave data/checkpoints/hl_rlpd alone when the run finishes (ship it later with ship-hl)"),
         option("--smoothness", type=non_negative_float, default=None,
                help="beyond SERL: CAPS' temporal smoothness weight in the actor's loss (default 0: SERL's RLPD; "
                     "agents/high_level/rlpd.py)")),
    ),
    "ship-hl": Command(
        "paper_repro.agents.high_level.ship:main",
        "replace data/checkpoints/hl_rlpd with the best policy of a train-hl run (one atomic swap)",
        (option("--run-name", default=None, help="run folder under data/runs (default: train-hl's run)"),),
    ),
    "table-tests": Command(
        "paper_repro.experiments.table_tests:run",
        "HL success rates to seen and unseen goal areas, paper beside ours, + trajectory figures",
        (option("--record", action="store_true", help="rerun recordings of the first episode per area"),
         workers_option()),
    ),
    "table-generalisation": Command(
        "paper_repro.experiments.table_generalisation:run",
        "beyond the paper: the paper's HL policy and the randomised ones on the paper's areas, occluded areas and "
        "held-out layouts (+ the curve over training layouts); reuses the finished episodes of unchanged policies",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every policy again (default: reuse the episodes that build/ or the committed "
                     "data/results/table_generalisation.json hold for the same protocol, episode code, LL and "
                     "policy files)")),
    ),
    "table-colours": Command(
        "paper_repro.experiments.table_colours:run",
        "beyond the paper: shape or colour? the randomised policy and its colour-randomised twin on the lying "
        "capsule painted orange and on table-generalisation's sets (a)-(c), both measured here; resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate both policies again (default: reuse the episodes build/ or the committed "
                     "data/results/table_colours.json hold for the same protocol, code, machine, LL and policy)")),
    ),
    "table-seed-ensembles": Command(
        "paper_repro.experiments.table_seed_ensembles:run",
        "beyond the paper: each randomised pipeline's RLPD seeds, three at a time, flown as one policy (the medoid "
        "of their subgoals) on table-colours' sets (a)-(c), beside the members' own records; resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every ensemble again (default: reuse the episodes build/ or the committed "
                     "data/results/table_seed_ensembles.json hold for the same protocol, code, machine, LL and "
                     "members)")),
    ),
    "table-clearance": Command(
        "paper_repro.experiments.table_clearance:run",
        "beyond the paper: the clearance-shaped colour twin's RLPD seeds beside the colour twin's on table-colours' "
        "sets (a)-(c) and issue 16's targets, with each pipeline's closest passes; resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every seed again (default: reuse the episodes build/ or the committed "
                     "data/results/table_clearance.json hold for the same protocol, code, machine, LL and policy)")),
    ),
    "table-interventions": Command(
        "paper_repro.experiments.table_interventions:run",
        "beyond the paper: the intervention-trained colour twin's RLPD seeds, without and with clearance shaping, "
        "beside the colour twin's and the clearance-shaped twin's on table-colours' sets (a)-(c) and issue 16's "
        "targets, with their closest passes and how often the expert flew in training; resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every seed again (default: reuse the episodes build/ or the committed "
                     "data/results/table_interventions.json hold for the same protocol, code, machine, LL and policy)")),
    ),
    "table-intervention-ensembles": Command(
        "paper_repro.experiments.table_intervention_ensembles:run",
        "beyond the paper: each intervention pipeline's RLPD seeds, three at a time, flown as one policy (the medoid "
        "of their subgoals) on table-colours' sets (a)-(c), beside the members' own records in table-interventions; "
        "resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every ensemble again (default: reuse the episodes build/ or the committed "
                     "data/results/table_intervention_ensembles.json hold for the same protocol, code, machine, LL "
                     "and members)")),
    ),
    "table-ensemble-sizes": Command(
        "paper_repro.experiments.table_ensemble_sizes:run",
        "beyond the paper: every trained RLPD seed of each intervention pipeline flown as one committee (the medoid "
        "of their subgoals) on table-colours' sets (a)-(c), against the same seeds alone and three at a time; resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every committee again (default: reuse the episodes build/ or the committed "
                     "data/results/table_ensemble_sizes.json hold for the same protocol, code, machine, LL "
                     "and members)")),
    ),
    "table-ensemble-draws": Command(
        "paper_repro.experiments.table_ensemble_draws:run",
        "beyond the paper: more groups of three of each intervention pipeline's RLPD seeds, drawn at random from "
        "those table-intervention-ensembles does not fly, flown by the medoid on table-colours' sets (a)-(c): "
        "how many groups of three meet every target; resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every drawn group again (default: reuse the episodes build/ or the committed "
                     "data/results/table_ensemble_draws.json hold for the same protocol, code, machine, LL "
                     "and members)")),
    ),
    "table-sticky-ensembles": Command(
        "paper_repro.experiments.table_sticky_ensembles:run",
        "beyond the paper: the ensembles of table-intervention-ensembles and table-ensemble-sizes flown by the sticky "
        "medoid (the member flown keeps flying while it stays in the central half of the committee), beside the "
        "medoid's records on the same episodes; resumes",
        (workers_option(),
         option("--fresh", action="store_true",
                help="evaluate every ensemble again (default: reuse the episodes build/ or the committed "
                     "data/results/table_sticky_ensembles.json hold for the same protocol, code, machine, LL "
                     "and members)")),
    ),
    "sweep": Command(
        "paper_repro.experiments.sweep:main",
        "train and evaluate N seeds of the LL and the HL pipeline on Ray (local, or RAY_ADDRESS); resumes; "
        "then sweep-report",
        (option("--n", type=positive_int, default=5, help="seeds per kind: 1..N (default 5)"),
         option("--hl-n", dest="hl_n", type=positive_int, default=None,
                help="HL seeds: 1..HL_N (default: --n); HL trials are ~3x as long as LL trials"),
         option("--kinds", nargs="+", default=(), metavar="KIND",
                help="trial kinds to run: ll, hl (default: both)"),
         option("--cpus", type=positive_int, default=None,
                help="CPUs of the local Ray instance (default: every core; ignored with RAY_ADDRESS)"),
         option("--no-report", dest="report", action="store_false", help="skip sweep-report afterwards"),
         option("--refresh-trajectory", dest="refresh_trajectory", action="store_true",
                help="train nothing: measure the finished HL trials' learned trajectory runs again (on their shipped "
                     "policies) where they ended by an older rule, then sweep-report")),
    ),
    "sweep-report": Command(
        "paper_repro.experiments.sweep_report:main",
        "tables over seeds (figures/table_seeds_*) and the claim table (figures/table_claims) from the sweep's results",
    ),
    "expert-success": Command(
        "paper_repro.experiments.demos:expert_success",
        "measure the scripted expert's success rate on the training goal areas (paper: 30 per area)",
        (option("--episodes", type=positive_int, default=None, help="episodes per goal area (default 30, smoke 2)"),
         option("--controller", choices=LL_CONTROLLERS, default=None,
                help="LL controller (default: the learned one when shipped)"),
         workers_option()),
    ),
}


def all_commands() -> dict[str, Command]:
    """``COMMANDS`` plus one command per reproduction step (an explicit entry wins)."""
    from paper_repro.experiments import reproduce  # light: a list of names, no experiment code

    commands = dict(COMMANDS)
    for step in reproduce.STEPS:
        options = (workers_option(),) if step.parallel else ()
        commands.setdefault(step.name, Command(step.target, step.help, options, issue=step.issue))
    return commands


def is_built(command: Command) -> bool:
    return command.issue is None or targets.exists(command.target)


def build_parser(commands: dict[str, Command]) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m paper_repro",
        description="Reproducibility kit for Shafer & Gal, end-to-end hierarchical RL for an AUV.",
        epilog="Scale: PAPER_REPRO_SCALE=smoke|paper (default paper). "
               "Each make target runs one of these commands.",
    )
    parser.add_argument("--version", action="version", version=f"paper_repro {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="<command>", required=True,
                                       title="commands")
    for name, command in commands.items():
        text = command.help if is_built(command) else (
            f"{command.help} [not built yet: issue {command.issue}]")
        sub = subparsers.add_parser(name, help=text, description=text)
        for flags, kwargs in command.options:
            sub.add_argument(*flags, **kwargs)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv``, run one command, return the process exit code."""
    commands = all_commands()
    arguments = vars(build_parser(commands).parse_args(argv))
    name = arguments.pop("command")
    command = commands[name]
    if not is_built(command):
        print(f"not built yet: {name} (issue {command.issue})", file=sys.stderr)
        return 1
    try:
        config.scale()  # a bad PAPER_REPRO_SCALE stops here, before any work or write
        targets.resolve(command.target)(**arguments)
    except (ConfigError, DataError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0

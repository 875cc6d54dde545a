"""``train-hl-clearance``: the colour twin's HL pipeline with clearance shaping in its RLPD reward.

``table-colours`` shows every randomised pipeline missing the paper's scene by collisions: a seed
clips the cone beside the near-cube area, another the capsule behind the cylinder, and a third of
the twin's successful runs pass nearer than 0.6 m to an obstacle, where the expert's route keeps 1 m.
This trains the colour twin (``train-hl-randomised --colours``: the same demos, the same trunk, the
same RLPD settings and budget, the same colour-randomised layouts) with one change, the training
env's reward: ``agents.high_level.clearance`` charges each HL step the clearance missing below the
expert's 1 m (``ClearanceShaping``). The policy sees what the twin sees; only what it is paid for
passing close differs, so ``table-clearance`` can set the two pipelines' seeds side by side.

  data/runs/hl_rlpd_randomised_colours_clearance[_seed<K>]/         the run (resumable like train-hl's)
  data/checkpoints/hl_rlpd_randomised_colours_clearance[_seed<K>]/  the shipped policy

The demos and trunk are the colour twin's (recorded or pretrained here when missing, into the same
folders, so either command resumes them). The run folder keeps the shaping it was trained with
(``shaping.json``); a resume with other numbers is refused.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

from paper_repro import atomic, paths
from paper_repro.agents.high_level.clearance import ClearancePenalty, ClearanceShaping
from paper_repro.config import ConfigError, HLTrainConfig
from paper_repro.experiments import randomised_hl

SHAPING = ClearanceShaping()
SCENES = randomised_hl.scenes(0, colours=True)  # the colour twin's layouts, demos and trunk
NAME = f"{SCENES}_clearance"
SHAPING_FILE = "shaping.json"


def shipped_name(seed: int = 0) -> str:
    from paper_repro.agents.high_level import policy as policy_lib

    return f"{policy_lib.SHIPPED_DIR}_{NAME}{randomised_hl.seed_suffix(seed)}"


def shipped_dir(seed: int = 0) -> Path:
    """The shipped policy of RLPD seed ``seed`` (this scale's, else the checkout's)."""
    return paths.shipped(f"checkpoints/{shipped_name(seed)}")


def seed_folders() -> dict[int, Path]:
    """{RLPD seed: folder} of the trained seeds, in seed order."""
    found = {seed: shipped_dir(seed) for seed in range(randomised_hl.MAX_SEEDS + 1)}
    return {seed: folder for seed, folder in found.items() if (folder / "policy.npz").exists()}


def train_config(seed: int = 0, **overrides: Any) -> HLTrainConfig:
    """The colour twin's train config with RLPD seed ``seed``, in a run folder of its own."""
    twin = randomised_hl.train_config(0, seed=seed, colours=True, **overrides)
    base = HLTrainConfig.for_scale(seed=seed, **overrides)
    return dataclasses.replace(twin, run_name=f"{base.run_name}_{NAME}{randomised_hl.seed_suffix(seed)}")


def check_shaping(run_folder: Path, shaping: ClearanceShaping, fresh: bool) -> None:
    """Refuse to resume a run trained with other shaping numbers; record them in a new run."""
    path = run_folder / SHAPING_FILE
    wanted = dataclasses.asdict(shaping)
    if path.exists() and not fresh:
        found = json.loads(path.read_text())
        if found != wanted:
            raise ConfigError(f"{run_folder} was trained with clearance shaping {found}, not {wanted}: resume it "
                              "with those numbers or start over (--fresh)")
        return
    run_folder.mkdir(parents=True, exist_ok=True)
    atomic.write_json(path, wanted)


def run(seed: int = 0, fresh: bool = False, demo_env=None, env=None, allow_random_trunk: bool = False,
        progress: bool = True) -> dict[str, Any]:
    """Demos and trunk (the colour twin's, made if missing), RLPD with clearance shaping, and shipping; the
    training summary. ``demo_env`` replaces the recording env, ``env`` the plain HL env that the shaping
    wraps, and ``allow_random_trunk`` skips pretraining (tests)."""
    from paper_repro.agents.high_level import evaluate, pretrain, ship as ship_lib
    from paper_repro.agents.high_level.train import train

    hl = train_config(seed)  # a bad seed: an error before any work
    run_folder = paths.run_dir(hl.run_name)
    # The twin's demos, resumed (never re-recorded here: they are the twin's too); randomised_hl's recorder
    # is used as it is, since making it public would change a file of table-colours' import closure.
    demos = randomised_hl._record(randomised_hl.demo_config(0, colours=True),
                                  paths.demos_dir() / f"expert_demos_{SCENES}", False, demo_env, progress)
    trunk = pretrain.randomised_output_path(SCENES)
    if not allow_random_trunk and not trunk.exists():
        pretrain.train(pretrain.config_for_scenes(SCENES), output=trunk, progress=progress)
    check_shaping(run_folder, SHAPING, fresh)
    plain = env or evaluate.make_env(controller=hl.controller, env_config=hl.env)
    shaped = ClearancePenalty(plain, SHAPING)
    try:
        summary = train(hl, demo_path=demos, fresh=fresh, ship=False, trunk_path=trunk, env=shaped,
                        allow_random_trunk=allow_random_trunk, progress=progress)
    finally:
        if env is None:
            plain.close()
    if fresh:  # train() emptied the run folder: the shaping goes back in
        check_shaping(run_folder, SHAPING, False)
    target = paths.checkpoints_dir() / shipped_name(seed)
    ship_lib.ship(run_folder, target=target)
    print(f"train-hl-clearance: {summary['env_steps']} env steps, {summary['wall_clock_s'] / 60:.1f} min; shipped "
          f"to {target}")
    return {**summary, "shipped": str(target), "demos_path": str(demos), "trunk": str(trunk), "seed": seed,
            "shaping": dataclasses.asdict(SHAPING)}

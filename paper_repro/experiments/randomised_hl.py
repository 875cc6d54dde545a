"""``train-hl-randomised``: the HL pipeline on randomised scenes, shipped beside the paper's policy.

The paper trains in one scene from one start and says its generalisation "is currently tied to the
diversity of the training data". This trains the same HL (the kit's RLPD trainer, same settings)
on randomised layouts of the paper's training primitives (``scenario.random_layout``): the
expert's demos on those layouts, the trunks pretrained on their imagery, and RLPD episodes that
each fly in a seeded training layout. ``--layouts N`` limits every step to the first N layouts
(seeds 0..N-1; 0 = unlimited), for the curve of held-out success against training layouts:

  data/demos/expert_demos_randomised[_N]/        the demos (one per layout when unlimited)
  data/checkpoints/encoder_randomised[_N]/       the pretrained trunk (pretrain-encoder --scenes)
  data/runs/hl_rlpd_randomised[_N]/              the run (resumable like train-hl's)
  data/checkpoints/hl_rlpd_randomised[_N]/       the shipped policy (ship-hl's atomic swap)

``--plus-training`` trains a third policy, ``hl_rlpd_randomised_plus_training``, on unlimited layouts
with the paper's scene mixed in (``scenario.TRAINING_SCENE_SHARE`` of the RLPD episodes, to its seen
areas): it learns from both demo sets, the unlimited layouts' and the paper's (``make demos``'
folder, recorded here if missing, by the same config and so resumable by either command), from the
unlimited layouts' trunk, into ``data/runs/hl_rlpd_randomised_plus_training/``. Its ``--fresh``
restarts the run only: the demos it borrows are resumed, never re-recorded.

``--boxes`` trains a fourth, ``hl_rlpd_randomised_boxes``, on unlimited layouts of boxes and cones
(``scenario.random_layout(boxes=True)``: the cubes stretched up to as long and as low as the paper's
lying cylinder), from its own demos (``expert_demos_randomised_boxes``) and the unlimited cube-and-cone
layouts' trunk: every policy trained on cubes and cones clipped the cylinder on the way to the goals
behind it, and this asks whether obstacles of its shape in training fix that. The trunk is shared
because its pretext labels (distances, obstacle pixels, sonar ranges) are geometry of any shape.

``--capsule`` trains a fifth, ``hl_rlpd_randomised_capsule``, on the training layouts of benchmark set
(c)'s family (``scenario.random_layout(capsule=True)``: 3-5 cubes and cones, one of them the lying
capsule, a goal area behind it), from its own demos (``expert_demos_randomised_capsule``) and the
same trunk as the boxes' run: the paper blames its unseen-area misses on its training data, and this
asks whether the cylinder's shape among the training primitives fixes the misses behind it. Its (c)
layouts are held-out seeds of a family it trained on, not a new shape.

``--colours`` trains a sixth, ``hl_rlpd_randomised_colours``, on the unlimited layouts of cubes and
cones, the same geometry seed for seed, with every obstacle in a random colour
(``scenario.random_layout(colours=True)``), from its own demos and a trunk pretrained on their
imagery (``encoder_randomised_colours``): the cube-and-cone policies flew into the paper's grey-blue
capsule but avoided it recoloured orange, so this asks whether appearance randomisation (domain
randomisation of the obstacles' colours) makes them avoid obstacles by shape. The capsule stays out
of training, so (c) is still a new shape for it.

``--colours --plus-training --recoloured-training`` trains a seventh,
``hl_rlpd_randomised_colours_plus_recoloured_training``: the same mixture with the paper's scene in
new random colours each episode (``scenario.TRAINING_RANDOM_COLOURS``), and the paper's demos recorded
so (``expert_demos_training_random_colours``, 80 demos, one draw of colours each) instead of the
paper's own. Mixed in as it is, the scene is the one draw whose colours never change, and both seeds
of that twin flew into its capsule on the way behind it (``table-colours``), so this asks whether
repainting it in training keeps both the seen areas and the capsule.

``--colours --gaps`` trains an eighth, ``hl_rlpd_randomised_colours_gaps``, on the colour layouts with
a third goal area in the gap between two obstacles (``scenario.random_layout(gaps=True)``), from its
own demos (``expert_demos_randomised_colours_gaps``, a third of them to the gaps) and the colours'
trunk (the same imagery). The paper's seen areas "near cube" and "near cylinder" lie in such gaps,
closer to an obstacle than any behind-goal of a layout, and every colour policy's misses there were
collisions with the obstacle beside the area; this asks whether training on gaps keeps the seen areas.

``--seed K`` (K >= 1) trains the same pipeline again with RLPD seed K (its initialisation, batch
sampling and acting keys; the demos and the trunk are seed 0's, shared), into
``data/runs/hl_rlpd_randomised[...]_seed<K>/`` and ``data/checkpoints/hl_rlpd_randomised[...]_seed<K>/``:
one training run is one draw, and ``table-generalisation`` reports every seed it finds beside the
shipped seed 0, so a gain or a miss can be told from the seed's luck.

Every step resumes. ``--fresh`` re-records the demos and restarts the run; the trunk is kept
unless ``--fresh-trunk``, because its frames are poses drawn over the layouts, not the demos, so
neither the expert nor the subgoal frame changes them. Nothing of the paper's pipeline (its demos,
trunk, run, shipped policy) is touched; the paper's policy stays the default for the paper's tables.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from paper_repro import paths
from paper_repro.config import ConfigError, DemoConfig, HLTrainConfig
from paper_repro.scenario import (BOXES_SUFFIX, CAPSULE_SUFFIX, COLOURS_SUFFIX, GAPS_SUFFIX,
                                  PLUS_RECOLOURED_TRAINING_SUFFIX, PLUS_TRAINING_SUFFIX, RANDOMISED,
                                  TRAINING_RANDOM_COLOURS, check_training_layout_seed, randomised_scenes)

# The variants of unlimited layouts, by flag: (scenario suffix, what is trained on unlimited layouts).
VARIANTS = {"plus_training": (PLUS_TRAINING_SUFFIX, "the paper's scene is mixed into"),
            "boxes": (BOXES_SUFFIX, "boxes are trained on"),
            "capsule": (CAPSULE_SUFFIX, "capsule layouts are trained on"),
            "colours": (COLOURS_SUFFIX, "colour-randomised layouts are trained on")}
# The one pair of variants trained together: the colours' layouts with the paper's scene mixed in.
COMBINED = ("plus_training", "colours")
# The variants whose layouts differ, so they record demos of their own: boxes and capsule borrow the
# unlimited layouts' trunk; colours, whose imagery differs, pretrains its own.
OWN_DEMOS = {"boxes": "the boxes' run", "capsule": "the capsule layouts' run", "colours": "the colours' run",
             "gaps": "the gap layouts' run"}


def scenes(layouts: int, plus_training: bool = False, boxes: bool = False, capsule: bool = False,
           colours: bool = False, recoloured_training: bool = False, gaps: bool = False) -> str:
    """The scenario name of ``layouts`` training layouts (0: unlimited): ``randomised[_N]``, or with
    one variant flag (unlimited layouts only) ``randomised_plus_training``, ``randomised_boxes``,
    ``randomised_capsule`` or ``randomised_colours``, or with both ``plus_training`` and ``colours``
    ``randomised_colours_plus_training`` (``randomised_colours_plus_recoloured_training`` with
    ``recoloured_training``, which repaints the paper's scene mixed in), or with ``colours`` and ``gaps``
    ``randomised_colours_gaps`` (a third goal area between two obstacles)."""
    if recoloured_training and not (plus_training and colours):
        raise ConfigError("recoloured_training without plus_training and colours is not allowed: it repaints the "
                         "paper's scene that plus_training mixes into the colour layouts (--colours --plus-training "
                         "--recoloured-training)")
    if gaps and (not colours or plus_training):
        raise ConfigError("gaps without colours, or with plus_training, is not allowed: it adds a goal area between "
                         "two obstacles to the colour layouts (--colours --gaps)")
    if isinstance(layouts, bool) or not isinstance(layouts, int) or layouts < 0:
        raise ConfigError(f"layouts = {layouts!r} is not allowed: use 0 (unlimited) or a number of layouts >= 1")
    if layouts:
        try:
            check_training_layout_seed(layouts - 1, f"layouts = {layouts}: its largest layout seed")
        except ValueError as error:
            raise ConfigError(str(error)) from None
    chosen = [flag for flag, value in zip(VARIANTS, (plus_training, boxes, capsule, colours)) if value]
    if len(chosen) > 1 and tuple(chosen) != COMBINED:
        raise ConfigError(f"{' with '.join(chosen)} is not allowed: train one of the variants at a time, or "
                         f"{' with '.join(COMBINED)}")
    if chosen and layouts:
        raise ConfigError(f"layouts = {layouts} with {chosen[0]} is not allowed: {VARIANTS[chosen[0]][1]} unlimited "
                         "layouts only (layouts = 0)")
    if recoloured_training:
        return RANDOMISED + COLOURS_SUFFIX + PLUS_RECOLOURED_TRAINING_SUFFIX
    if gaps:
        return RANDOMISED + COLOURS_SUFFIX + GAPS_SUFFIX
    if chosen:  # the combined name puts the layouts' suffix first: randomised_colours_plus_training
        return RANDOMISED + "".join(VARIANTS[flag][0] for flag in reversed(chosen))
    return RANDOMISED if layouts == 0 else f"{RANDOMISED}_{layouts}"


def seed_suffix(seed: int) -> str:
    """``""`` for seed 0 (the shipped names), ``"_seed<K>"`` for another RLPD seed."""
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**31:
        raise ConfigError(f"seed = {seed!r} is not allowed: use an integer in [0, 2^31) (0: the shipped run)")
    return f"_seed{seed}" if seed else ""


def shipped_name(layouts: int, plus_training: bool = False, seed: int = 0, boxes: bool = False,
                 capsule: bool = False, colours: bool = False, recoloured_training: bool = False,
                 gaps: bool = False) -> str:
    """The shipped policy's folder name under ``data/checkpoints``."""
    from paper_repro.agents.high_level import policy as policy_lib

    name = scenes(layouts, plus_training, boxes, capsule, colours, recoloured_training, gaps)
    return f"{policy_lib.SHIPPED_DIR}_{name}{seed_suffix(seed)}"


def shipped_dir(layouts: int, plus_training: bool = False, seed: int = 0, boxes: bool = False,
                capsule: bool = False, colours: bool = False, recoloured_training: bool = False,
                gaps: bool = False) -> Path:
    """The shipped policy trained on ``layouts`` layouts (this scale's, else the checkout's)."""
    name = shipped_name(layouts, plus_training, seed, boxes, capsule, colours, recoloured_training, gaps)
    return paths.shipped(f"checkpoints/{name}")


MAX_SEEDS = 64  # other seeds looked for beside a shipped policy


def other_seeds(layouts: int = 0, plus_training: bool = False, boxes: bool = False, capsule: bool = False,
                colours: bool = False, recoloured_training: bool = False, gaps: bool = False) -> dict[int, Path]:
    """The policies of seeds K >= 1 (``--seed K``) that exist beside the shipped seed 0: {K: folder}."""
    found = {k: shipped_dir(layouts, plus_training, k, boxes, capsule, colours, recoloured_training, gaps)
             for k in range(1, MAX_SEEDS + 1)}
    return {k: folder for k, folder in found.items() if (folder / "policy.npz").exists()}


def train_config(layouts: int = 0, plus_training: bool = False, seed: int = 0, boxes: bool = False,
                 capsule: bool = False, colours: bool = False, recoloured_training: bool = False,
                 gaps: bool = False, **overrides: Any) -> HLTrainConfig:
    """train-hl's config at this scale, flying in the randomised layouts (and the paper's scene), with
    RLPD seed ``seed``."""
    suffix = seed_suffix(seed)
    base = HLTrainConfig.for_scale(seed=seed, **overrides)
    name = scenes(layouts, plus_training, boxes, capsule, colours, recoloured_training, gaps)
    env = dataclasses.replace(base.env, scenario=name, goal_areas=randomised_scenes(name).goal_areas)
    return dataclasses.replace(base, env=env, run_name=f"{base.run_name}_{name}{suffix}")


def demo_config(layouts: int = 0, boxes: bool = False, capsule: bool = False, colours: bool = False,
                gaps: bool = False, **overrides: Any) -> DemoConfig:
    """``make demos``' config at this scale, on the randomised layouts (of boxes and cones with ``boxes``,
    with the capsule with ``capsule``, in random colours with ``colours``, with a gap area with ``gaps``)."""
    own = boxes or capsule or colours
    scenario = scenes(layouts, boxes=boxes, capsule=capsule, colours=colours, gaps=gaps) if own else RANDOMISED
    return DemoConfig.for_scale(scenario=scenario, layouts=layouts, **overrides)


def run(layouts: int = 0, fresh: bool = False, fresh_trunk: bool = False, plus_training: bool = False,
        seed: int = 0, boxes: bool = False, capsule: bool = False, colours: bool = False,
        recoloured_training: bool = False, gaps: bool = False, demo_env=None, env=None,
        allow_random_trunk: bool = False, progress: bool = True) -> dict[str, Any]:
    """Demos, trunk pretraining, HL training and shipping on ``layouts`` layouts (with
    ``plus_training``, on unlimited layouts and the paper's scene; with ``boxes``, on unlimited
    layouts of boxes and cones; with ``capsule``, on unlimited layouts that hold the capsule; with
    ``colours``, on unlimited layouts in random colours, from a trunk of their own; with all three of
    ``colours``, ``plus_training`` and ``recoloured_training``, on those with the paper's scene mixed in
    repainted each episode, and the paper's demos recorded so; with ``colours`` and ``gaps``, on the colour
    layouts with a goal area between two obstacles too, from their own demos and the colours' trunk), RLPD
    seed ``seed``; the training summary.

    ``fresh``: re-record the demos and restart the run; ``fresh_trunk``: also pretrain the trunk again.
    Another seed's ``fresh`` restarts its run only: the demos and the trunk are seed 0's. The boxes'
    and the capsule layouts' runs record their own demos and borrow the unlimited layouts' trunk.

    ``demo_env`` / ``env`` replace the recording and training envs and ``allow_random_trunk`` skips
    pretraining (tests)."""
    from paper_repro.agents.high_level import pretrain, ship as ship_lib
    from paper_repro.agents.high_level.train import train
    from paper_repro.demos import dataset as ds

    flags = dict(boxes=boxes, capsule=capsule, colours=colours, recoloured_training=recoloured_training, gaps=gaps)
    name = scenes(layouts, plus_training, **flags)  # a bad value: an error before any work
    hl = train_config(layouts, plus_training, seed, **flags)
    if fresh_trunk and seed:
        raise ConfigError(f"fresh_trunk with seed = {seed} is not allowed: the trunk is seed 0's, shared by every "
                         "seed; pretrain it again with seed 0's run")
    own = [flag for flag, value in (("boxes", boxes), ("capsule", capsule), ("gaps", gaps)) if value]  # borrow the trunk
    if fresh_trunk and own:
        lender = "--colours " if gaps else ""
        raise ConfigError(f"fresh_trunk with {own[0]} is not allowed: {OWN_DEMOS[own[0]]} borrows the "
                         f"{'colour' if gaps else 'unlimited'} layouts' trunk; pretrain it again with "
                         f"train-hl-randomised {lender}--fresh-trunk")
    layouts_name = scenes(layouts, colours=colours)  # the trunk's scenes: colours pretrains its own (gaps borrows it)
    demos_name = scenes(layouts, boxes=boxes, capsule=capsule, colours=colours, gaps=gaps)
    # The plus-training run and other seeds borrow seed 0's demos: --fresh restarts their run, never
    # re-records those.
    demos = [_record(demo_config(layouts, boxes, capsule, colours, gaps), paths.demos_dir() / f"expert_demos_{demos_name}",
                     fresh and not plus_training and not seed, demo_env, progress)]
    if recoloured_training:  # the paper's scene repainted: demos of its own, shared by every seed
        demos.append(_record(DemoConfig.for_scale(scenario=TRAINING_RANDOM_COLOURS.name),
                             paths.demos_dir() / f"expert_demos_{TRAINING_RANDOM_COLOURS.name}", fresh and not seed,
                             None, progress))
    elif plus_training:
        demos.append(_record(DemoConfig.for_scale(), ds.default_demo_path(), False, None, progress))
    trunk = pretrain.randomised_output_path(layouts_name)
    if not allow_random_trunk and (fresh_trunk or not trunk.exists()):
        pretrain.train(pretrain.config_for_scenes(layouts_name), output=trunk, progress=progress)
    summary = train(hl, demo_path=demos if plus_training else demos[0], fresh=fresh, ship=False, trunk_path=trunk,
                    env=env, allow_random_trunk=allow_random_trunk, progress=progress)
    target = paths.checkpoints_dir() / shipped_name(layouts, plus_training, seed, **flags)
    ship_lib.ship(paths.run_dir(hl.run_name), target=target)
    print(f"train-hl-randomised: {summary['env_steps']} env steps, {summary['wall_clock_s'] / 60:.1f} min; shipped "
          f"to {target}")
    return {**summary, "shipped": str(target), "demos_path": " + ".join(map(str, demos)), "trunk": str(trunk),
            "scenes": name, "seed": seed}


def _record(config: DemoConfig, folder: Path, fresh: bool, demo_env, progress: bool) -> Path:
    """Record (or resume) the expert's demos of ``config`` into ``folder``, in ``demo_env`` or its own env."""
    from paper_repro.demos import recorder

    own_env = demo_env is None
    demo_env = demo_env or recorder.make_env(config.controller, config.fog_density, config.noise,
                                             recorder.demo_env_config(config))
    try:
        recorded = recorder.record_demos(config, folder, env=demo_env, overwrite=fresh, progress=progress)
    finally:
        if own_env:
            demo_env.close()
    print(f"train-hl-randomised: {recorded.get('demos', '?')} demos on {config.scenario} in {folder}")
    return folder

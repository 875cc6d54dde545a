"""Training on randomised scenes (issue 16): demos on layouts, pretraining frames, the HL pipeline."""

from __future__ import annotations

import contextlib
import json

import numpy as np
import pytest

from paper_repro import config as config_lib, scenario as sc
from paper_repro.config import ConfigError, DemoConfig, PretrainConfig
from paper_repro.demos import dataset as ds, recorder


@contextlib.contextmanager
def _pretrained_trunk_at(trunk):
    """A trunk file at ``trunk`` for the pipeline to find (a stand-in, removed after, if none was there)."""
    existed = trunk.exists()
    trunk.parent.mkdir(parents=True, exist_ok=True)
    if not existed:
        trunk.write_bytes(b"a pretrained trunk")
    try:
        yield trunk
    finally:
        if not existed:
            trunk.unlink()


def test_demo_config_scenes_and_held_out_seeds():
    assert DemoConfig().scenario == "training" and DemoConfig().layouts == 0
    with pytest.raises(ConfigError, match=r"DemoConfig.scenario = 'randomised_dense' is not allowed"):
        DemoConfig(scenario="randomised_dense")  # a benchmark family only
    with pytest.raises(ConfigError, match=r"DemoConfig.layouts = 1000001 is not allowed: its largest layout seed = "
                                          r"1000000 is a held-out benchmark layout; training uses layout seeds "
                                          r"0..999999 only"):
        DemoConfig(scenario="randomised", layouts=1_000_001)
    cfg = DemoConfig(scenario="randomised", layouts=3, n_episodes=7)
    assert [recorder.demo_layout_seed(cfg, k) for k in range(7)] == [0, 1, 2, 0, 1, 2, 0]
    assert recorder.demo_layout_seed(DemoConfig(scenario="randomised"), 5) == 5
    assert recorder.demo_layout_seed(DemoConfig(), 5) is None


def test_the_papers_recording_settings_are_unchanged():
    # the scene fields are left out at their defaults: recordings made before them still resume
    settings = recorder._settings(DemoConfig(), "pd", "held")
    assert "scenario" not in settings["config"] and "layouts" not in settings["config"]
    assert recorder._settings(DemoConfig(scenario="randomised", layouts=2), "pd", "held")["config"]["layouts"] == 2


def test_expert_demos_on_randomised_layouts(tmp_path):
    cfg = DemoConfig(n_episodes=2, scenario="randomised", layouts=1, controller="pd", nearby_every=0)
    summary = recorder.record_demos(cfg, tmp_path / "demos", progress=False)
    assert summary["demos"] == 2 and summary["demos_missing"] == []
    episodes = ds.load_dataset(tmp_path / "demos")
    layout = sc.random_layout(0)
    for k, episode in enumerate(episodes):
        meta = episode.metadata
        assert meta["layout_seed"] == 0 and meta["scenario"] == layout.name and meta["success"]
        assert meta["goal_area"] == sc.LAYOUT_GOAL_AREAS[k % 2]
        area = layout.goal_area(meta["goal_area"])
        assert np.all(np.abs(np.asarray(meta["goal"][:3]) - area.center) <= np.asarray(area.half_extents) + 1e-9)
        # the expert went around: its route is longer than the straight line the obstacle blocks
        assert meta["route_length"] > np.linalg.norm(np.subtract(meta["goal"][:2], layout.start_position[:2]))
        assert np.allclose(episode.poses[0][:2], layout.start_position[:2], atol=0.05)
    again = recorder.record_demos(cfg, tmp_path / "demos", progress=False)  # resumes: nothing to do
    assert again["recorded_now"] == 0
    with pytest.raises(ds.DatasetError, match=r"other settings \(config.layouts: 1 -> 2\)"):
        recorder.record_demos(DemoConfig(n_episodes=2, scenario="randomised", layouts=2, controller="pd",
                                         nearby_every=0), tmp_path / "demos", progress=False)


def test_pretraining_on_randomised_scenes(tmp_path):
    from paper_repro.agents.high_level import pretrain

    assert PretrainConfig().hashed() == {k: v for k, v in config_lib.describe(PretrainConfig()).items()
                                         if k not in ("scenes", "layout_block")}
    with pytest.raises(ConfigError, match=r"PretrainConfig.scenes = 'randomised_capsule' is not allowed"):
        PretrainConfig(scenes="randomised_capsule")
    cfg = pretrain.config_for_scenes("randomised_2", frames=6, layout_block=3, open_water_fraction=0.0)
    assert cfg.x_range == pretrain.RANDOMISED_POSE_RANGE
    assert pretrain.block_layout(cfg, 0) == sc.random_layout(0) and pretrain.block_layout(cfg, 3) == sc.random_layout(1)
    frames = pretrain.generate(cfg, progress=False)
    assert frames["camera"].shape == (6, 84, 84, 3)
    # obstacles are in view: some frames' obstacle-fraction labels are non-zero
    grid = pretrain.DEPTH_GRID ** 2
    assert np.max(frames["camera_labels"][:, grid:]) > 0.05
    assert pretrain.dataset_path(cfg) != pretrain.dataset_path(PretrainConfig.for_scale())


def test_train_hl_randomised_pipeline_smoke():
    from paper_repro.envs.high_level import HighLevelEnv
    from paper_repro.experiments import randomised_hl

    with pytest.raises(ValueError, match=r"layouts = 1000001: its largest layout seed = 1000000 is a held-out"):
        randomised_hl.scenes(1_000_001)
    hl = randomised_hl.train_config(1)
    assert hl.env.scenario == "randomised_1" and hl.run_name.endswith("_randomised_1")
    demo_cfg = randomised_hl.demo_config(1)
    demo_env = recorder.make_env("pd", demo_cfg.fog_density, demo_cfg.noise, recorder.demo_env_config(demo_cfg))
    env = HighLevelEnv(hl.env, controller="pd")
    try:
        summary = randomised_hl.run(1, demo_env=demo_env, env=env, allow_random_trunk=True, progress=False)
    finally:
        demo_env.close()
        env.close()
    assert summary["env_steps"] >= hl.total_env_steps
    shipped = randomised_hl.shipped_dir(1)
    assert (shipped / "policy.npz").exists() and shipped.name == "hl_rlpd_randomised_1"
    run_config = json.loads((randomised_hl.paths.run_dir(hl.run_name) / "config.json").read_text())
    assert run_config["config"]["env"]["scenario"] == "randomised_1"


def test_fresh_keeps_the_pretrained_trunk_unless_asked(monkeypatch):
    """``--fresh`` re-records the demos and restarts the run; the trunk, whose frames do not depend
    on the demos, is pretrained again only when missing or with ``--fresh-trunk``."""
    from paper_repro.agents.high_level import pretrain, ship as ship_lib, train as train_lib
    from paper_repro.experiments import randomised_hl

    calls = []
    monkeypatch.setattr(recorder, "record_demos", lambda cfg, path, overwrite, **_: calls.append(("demos", overwrite))
                        or {"demos": 0})
    monkeypatch.setattr(pretrain, "train", lambda cfg, output, **_: calls.append(("pretrain", output)))
    monkeypatch.setattr(train_lib, "train", lambda hl, fresh, **_: calls.append(("train", fresh))
                        or {"env_steps": 0, "wall_clock_s": 0.0})
    monkeypatch.setattr(ship_lib, "ship", lambda *args, **kwargs: None)
    trunk = pretrain.randomised_output_path(randomised_hl.scenes(3))
    if trunk.exists():
        trunk.unlink()

    def run(**flags):
        calls.clear()
        randomised_hl.run(3, demo_env=object(), env=object(), progress=False, **flags)
        return list(calls)

    assert run() == [("demos", False), ("pretrain", trunk), ("train", False)]  # no trunk yet: pretrained
    trunk.parent.mkdir(parents=True, exist_ok=True)
    trunk.write_bytes(b"a pretrained trunk")
    assert run() == [("demos", False), ("train", False)]  # resumes every step, trunk kept
    assert run(fresh=True) == [("demos", True), ("train", True)]  # demos and run restarted, trunk kept
    assert run(fresh=True, fresh_trunk=True) == [("demos", True), ("pretrain", trunk), ("train", True)]
    trunk.unlink()


def test_plus_training_borrows_both_demo_sets_and_never_re_records_them(monkeypatch):
    """``--plus-training``: unlimited layouts with the paper's scene mixed in, learning from the layouts'
    demos and the paper's (``make demos``' folder); its ``--fresh`` restarts the run, never their demos."""
    from paper_repro.agents.high_level import pretrain, ship as ship_lib, train as train_lib
    from paper_repro.demos import dataset as ds
    from paper_repro.experiments import randomised_hl

    with pytest.raises(ValueError, match=r"layouts = 16 with plus_training is not allowed: the paper's scene is "
                                         r"mixed into unlimited layouts only"):
        randomised_hl.scenes(16, plus_training=True)
    hl = randomised_hl.train_config(0, plus_training=True)
    assert hl.env.scenario == "randomised_plus_training" and hl.run_name.endswith("_randomised_plus_training")
    assert randomised_hl.shipped_name(0, plus_training=True) == "hl_rlpd_randomised_plus_training"

    calls = []
    monkeypatch.setattr(recorder, "make_env", lambda *args, **kwargs: type("Env", (), {"close": lambda self: None})())
    monkeypatch.setattr(recorder, "record_demos", lambda cfg, path, overwrite, **_: calls.append(
        ("demos", cfg.scenario, path, overwrite)) or {"demos": 0})
    monkeypatch.setattr(pretrain, "train", lambda cfg, output, **_: calls.append(("pretrain", output)))
    monkeypatch.setattr(train_lib, "train", lambda hl, fresh, demo_path, trunk_path, **_: calls.append(
        ("train", hl.env.scenario, fresh, demo_path, trunk_path)) or {"env_steps": 0, "wall_clock_s": 0.0})
    monkeypatch.setattr(ship_lib, "ship", lambda *args, **kwargs: None)
    trunk = pretrain.randomised_output_path("randomised")  # the unlimited layouts' trunk
    with _pretrained_trunk_at(trunk):
        randomised_hl.run(0, fresh=True, plus_training=True, demo_env=object(), env=object(), progress=False)
    layouts_demos = randomised_hl.paths.demos_dir() / "expert_demos_randomised"
    assert calls == [("demos", "randomised", layouts_demos, False), ("demos", "training", ds.default_demo_path(), False),
                     ("train", "randomised_plus_training", True, [layouts_demos, ds.default_demo_path()], trunk)]


def test_another_rlpd_seed_trains_beside_the_shipped_run_on_its_demos_and_trunk(monkeypatch):
    """``--seed K``: the same pipeline with RLPD seed K, into ``..._seed<K>`` folders; seed 0's demos
    and trunk are shared, so its ``--fresh`` restarts only its run, and it never pretrains the trunk
    again."""
    from paper_repro.agents.high_level import pretrain, ship as ship_lib, train as train_lib
    from paper_repro.experiments import randomised_hl

    hl = randomised_hl.train_config(0, seed=2)
    assert hl.seed == 2 and hl.run_name == randomised_hl.train_config(0).run_name + "_seed2"
    assert randomised_hl.train_config(0).seed == 0
    assert randomised_hl.shipped_name(0, seed=2) == "hl_rlpd_randomised_seed2"
    assert randomised_hl.shipped_name(0, plus_training=True, seed=3) == "hl_rlpd_randomised_plus_training_seed3"
    assert randomised_hl.shipped_name(16) == "hl_rlpd_randomised_16"  # seed 0: the shipped names
    for bad in (-1, True, 1.5, "1"):
        with pytest.raises(ValueError, match=rf"seed = {bad!r} is not allowed: use an integer in \[0, 2\^31\)"):
            randomised_hl.train_config(0, seed=bad)

    calls = []
    monkeypatch.setattr(recorder, "record_demos", lambda cfg, path, overwrite, **_: calls.append(
        ("demos", path, overwrite)) or {"demos": 0})
    monkeypatch.setattr(pretrain, "train", lambda cfg, output, **_: calls.append(("pretrain", output)))
    monkeypatch.setattr(train_lib, "train", lambda hl, fresh, trunk_path, **_: calls.append(
        ("train", hl.run_name, hl.seed, fresh, trunk_path)) or {"env_steps": 0, "wall_clock_s": 0.0})
    monkeypatch.setattr(ship_lib, "ship", lambda run, target: calls.append(("ship", target.name)))
    with pytest.raises(ValueError, match=r"fresh_trunk with seed = 2 is not allowed: the trunk is seed 0's"):
        randomised_hl.run(3, seed=2, fresh=True, fresh_trunk=True, demo_env=object(), env=object(), progress=False)
    assert calls == []  # refused before any work
    trunk = pretrain.randomised_output_path(randomised_hl.scenes(3))
    with _pretrained_trunk_at(trunk):
        summary = randomised_hl.run(3, seed=2, fresh=True, demo_env=object(), env=object(), progress=False)
    demos = randomised_hl.paths.demos_dir() / "expert_demos_randomised_3"
    run_name = randomised_hl.train_config(3).run_name + "_seed2"  # the scale's run name, seed suffixed
    assert calls == [("demos", demos, False), ("train", run_name, 2, True, trunk), ("ship", "hl_rlpd_randomised_3_seed2")]
    assert summary["seed"] == 2


# The variants that fly layouts of their own: flag -> (scenario, why unlimited layouts only, who borrows the trunk).
OWN_DEMO_VARIANTS = {"boxes": ("randomised_boxes", "boxes are trained on unlimited", "the boxes' run borrows"),
                     "capsule": ("randomised_capsule", "capsule layouts are trained on unlimited",
                                 "the capsule layouts' run borrows")}


@pytest.mark.parametrize("flag", OWN_DEMO_VARIANTS)
def test_layout_variants_train_on_their_own_demos_and_the_layouts_trunk(monkeypatch, flag):
    """``--boxes`` (layouts of boxes and cones) and ``--capsule`` (layouts that hold the capsule):
    unlimited layouts, from demos recorded in them and the unlimited cube-and-cone layouts' trunk
    (never pretrained again by this run)."""
    from paper_repro.agents.high_level import pretrain, ship as ship_lib, train as train_lib
    from paper_repro.experiments import randomised_hl

    scenario, unlimited, borrows = OWN_DEMO_VARIANTS[flag]
    variant = {flag: True}
    assert randomised_hl.scenes(0, **variant) == scenario
    assert randomised_hl.shipped_name(0, seed=2, **variant) == f"hl_rlpd_{scenario}_seed2"
    hl = randomised_hl.train_config(0, **variant)
    assert hl.env.scenario == scenario and hl.env.goal_areas == sc.LAYOUT_GOAL_AREAS
    demo_cfg = randomised_hl.demo_config(0, **variant)
    assert demo_cfg.scenario == scenario and demo_cfg.layouts == 0
    assert recorder.demo_env_config(demo_cfg).scenario == scenario
    assert recorder.demo_layout_seed(demo_cfg, 5) == 5
    with pytest.raises(ValueError, match=rf"layouts = 16 with {flag} is not allowed: {unlimited}"):
        randomised_hl.scenes(16, **variant)
    with pytest.raises(ValueError, match=rf"plus_training with {flag} is not allowed"):
        randomised_hl.scenes(0, plus_training=True, **variant)
    with pytest.raises(ValueError, match=r"boxes with capsule is not allowed: train one of the variants at a time"):
        randomised_hl.scenes(0, boxes=True, capsule=True)

    calls = []
    monkeypatch.setattr(recorder, "record_demos", lambda cfg, path, overwrite, **_: calls.append(
        ("demos", cfg.scenario, path, overwrite)) or {"demos": 0})
    monkeypatch.setattr(pretrain, "train", lambda cfg, output, **_: calls.append(("pretrain", output)))
    monkeypatch.setattr(train_lib, "train", lambda hl, fresh, demo_path, trunk_path, **_: calls.append(
        ("train", hl.env.scenario, fresh, demo_path, trunk_path)) or {"env_steps": 0, "wall_clock_s": 0.0})
    monkeypatch.setattr(ship_lib, "ship", lambda run, target: calls.append(("ship", target.name)))
    with pytest.raises(ValueError, match=rf"fresh_trunk with {flag} is not allowed: {borrows}"):
        randomised_hl.run(0, fresh_trunk=True, demo_env=object(), env=object(), progress=False, **variant)
    assert calls == []  # refused before any work
    trunk = pretrain.randomised_output_path("randomised")
    with _pretrained_trunk_at(trunk):
        randomised_hl.run(0, fresh=True, demo_env=object(), env=object(), progress=False, **variant)
    demos = randomised_hl.paths.demos_dir() / f"expert_demos_{scenario}"
    assert calls == [("demos", scenario, demos, True), ("train", scenario, True, demos, trunk),
                     ("ship", f"hl_rlpd_{scenario}")]


def test_the_trunk_can_be_pretrained_on_box_layouts():
    from paper_repro.agents.high_level import pretrain

    assert pretrain.block_layout(pretrain.config_for_scenes("randomised_boxes"), 0).name.startswith("randomised_boxes_")


def _stub_pipeline(monkeypatch) -> list:
    """Replace the pipeline's steps (demos, pretraining, training, shipping) by stubs; the list they fill."""
    from paper_repro.agents.high_level import pretrain, ship as ship_lib, train as train_lib

    calls = []
    monkeypatch.setattr(recorder, "record_demos", lambda cfg, path, overwrite, **_: calls.append(
        ("demos", cfg.scenario, path, overwrite)) or {"demos": 0})
    monkeypatch.setattr(pretrain, "train", lambda cfg, output, **_: calls.append(("pretrain", cfg.scenes, output)))
    monkeypatch.setattr(train_lib, "train", lambda hl, fresh, demo_path, trunk_path, **_: calls.append(
        ("train", hl.env.scenario, fresh, demo_path, trunk_path)) or {"env_steps": 0, "wall_clock_s": 0.0})
    monkeypatch.setattr(ship_lib, "ship", lambda run, target: calls.append(("ship", target.name)))
    return calls


def test_the_colours_variant_trains_on_its_own_demos_and_its_own_trunk(monkeypatch):
    """``--colours``: the unlimited layouts in random colours, from demos recorded in them and a trunk
    pretrained on their imagery (the other trunks saw orange cubes and yellow cones only)."""
    from paper_repro.agents.high_level import pretrain
    from paper_repro.experiments import randomised_hl

    assert randomised_hl.scenes(0, colours=True) == "randomised_colours"
    assert randomised_hl.shipped_name(0, seed=3, colours=True) == "hl_rlpd_randomised_colours_seed3"
    assert randomised_hl.demo_config(0, colours=True).scenario == "randomised_colours"
    with pytest.raises(ConfigError, match=r"colours with capsule is not allowed|capsule with colours is not allowed"):
        randomised_hl.scenes(0, capsule=True, colours=True)
    assert pretrain.config_for_scenes("randomised_colours").scenes == "randomised_colours"
    assert pretrain.block_layout(pretrain.config_for_scenes("randomised_colours"), 0).name.startswith(
        "randomised_colours_")

    calls = _stub_pipeline(monkeypatch)
    trunk = pretrain.randomised_output_path("randomised_colours")
    with _pretrained_trunk_at(trunk):  # a trunk there: not pretrained again unless asked
        randomised_hl.run(0, fresh=True, colours=True, demo_env=object(), env=object(), progress=False)
    demos = randomised_hl.paths.demos_dir() / "expert_demos_randomised_colours"
    assert calls == [("demos", "randomised_colours", demos, True),
                     ("train", "randomised_colours", True, demos, trunk), ("ship", "hl_rlpd_randomised_colours")]
    calls.clear()
    with _pretrained_trunk_at(trunk):
        randomised_hl.run(0, fresh_trunk=True, colours=True, demo_env=object(), env=object(), progress=False)
    assert calls[1] == ("pretrain", "randomised_colours", trunk)


def test_colours_with_plus_training_mixes_the_papers_scene_into_the_colour_layouts(monkeypatch):
    """``--colours --plus-training``: the colour layouts with the paper's scene mixed in, learning from the
    colours' demos and the paper's, from the colours' trunk; its ``--fresh`` re-records neither demo set."""
    from paper_repro.agents.high_level import pretrain
    from paper_repro.demos import dataset as ds
    from paper_repro.experiments import randomised_hl

    assert randomised_hl.scenes(0, plus_training=True, colours=True) == "randomised_colours_plus_training"
    assert randomised_hl.shipped_name(0, plus_training=True, colours=True, seed=1) == \
        "hl_rlpd_randomised_colours_plus_training_seed1"
    hl = randomised_hl.train_config(0, plus_training=True, colours=True)
    assert hl.env.scenario == "randomised_colours_plus_training" and hl.env.goal_areas == sc.LAYOUT_GOAL_AREAS
    with pytest.raises(ConfigError, match=r"layouts = 16 with plus_training is not allowed"):
        randomised_hl.scenes(16, plus_training=True, colours=True)
    with pytest.raises(ConfigError, match=r"plus_training with boxes with colours is not allowed: train one of the "
                                          r"variants at a time, or plus_training with colours"):
        randomised_hl.scenes(0, plus_training=True, boxes=True, colours=True)

    calls = _stub_pipeline(monkeypatch)
    trunk = pretrain.randomised_output_path("randomised_colours")  # the colours' trunk, not the plain layouts'
    with _pretrained_trunk_at(trunk):
        randomised_hl.run(0, fresh=True, plus_training=True, colours=True, demo_env=object(), env=object(),
                          progress=False)
    colours_demos = randomised_hl.paths.demos_dir() / "expert_demos_randomised_colours"
    assert calls == [("demos", "randomised_colours", colours_demos, False),
                     ("demos", "training", ds.default_demo_path(), False),
                     ("train", "randomised_colours_plus_training", True, [colours_demos, ds.default_demo_path()], trunk),
                     ("ship", "hl_rlpd_randomised_colours_plus_training")]


def test_recoloured_training_repaints_the_papers_scene_and_records_its_demos_so(monkeypatch):
    """``--colours --plus-training --recoloured-training``: the same mixture with the paper's scene in new
    random colours each episode, learning from the colours' demos and the paper's scene's recorded so
    (its own, re-recorded by seed 0's ``--fresh``), from the colours' trunk."""
    from paper_repro.agents.high_level import pretrain
    from paper_repro.experiments import randomised_hl

    name = "randomised_colours_plus_recoloured_training"
    assert randomised_hl.scenes(0, plus_training=True, colours=True, recoloured_training=True) == name
    assert randomised_hl.shipped_name(0, plus_training=True, colours=True, recoloured_training=True, seed=2) == \
        f"hl_rlpd_{name}_seed2"
    for flags in ({}, {"plus_training": True}, {"colours": True}):
        with pytest.raises(ConfigError, match=r"recoloured_training without plus_training and colours is not "
                                              r"allowed: it repaints the paper's scene"):
            randomised_hl.scenes(0, recoloured_training=True, **flags)

    calls = _stub_pipeline(monkeypatch)
    trunk = pretrain.randomised_output_path("randomised_colours")
    colours_demos = randomised_hl.paths.demos_dir() / "expert_demos_randomised_colours"
    painted = randomised_hl.paths.demos_dir() / "expert_demos_training_random_colours"
    for seed, fresh in ((0, True), (1, True), (0, False)):
        calls.clear()
        with _pretrained_trunk_at(trunk):
            randomised_hl.run(0, fresh=fresh, plus_training=True, colours=True, recoloured_training=True, seed=seed,
                              demo_env=object(), env=object(), progress=False)
        shipped = f"hl_rlpd_{name}" + (f"_seed{seed}" if seed else "")
        assert calls == [("demos", "randomised_colours", colours_demos, False),
                         ("demos", "training_random_colours", painted, fresh and not seed),
                         ("train", name, fresh, [colours_demos, painted], trunk), ("ship", shipped)]


def test_expert_demos_in_the_repainted_papers_scene(tmp_path):
    """``DemoConfig(scenario="training_random_colours")``: the paper's scene and its seen areas, every
    obstacle in new colours on each demo; an env in the paper's scene as it is is refused."""
    cfg = DemoConfig(n_episodes=2, scenario="training_random_colours", controller="pd", nearby_every=0)
    assert recorder.demo_env_config(cfg).scenario == "training_random_colours"
    summary = recorder.record_demos(cfg, tmp_path / "demos", progress=False)
    assert summary["demos"] == 2 and summary["demos_missing"] == []
    episodes = ds.load_dataset(tmp_path / "demos")
    for episode in episodes:
        assert episode.metadata["scenario"] == "training_random_colours" and episode.metadata["success"]
        assert episode.metadata["goal_area"] in sc.SEEN_AREAS and "layout_seed" not in episode.metadata
    with pytest.raises(ValueError, match=r"DemoConfig.scenario = 'training_random_colours' but the env flies "
                                         r"scenario 'training'"):
        recorder.record_demos(cfg, tmp_path / "other", env=recorder.make_env(
            "pd", cfg.fog_density, cfg.noise, recorder.demo_env_config(DemoConfig())), progress=False)


@pytest.mark.parametrize("flag", [*OWN_DEMO_VARIANTS, "colours"])
def test_expert_demos_on_the_variants_layouts(tmp_path, flag):
    scenario = f"randomised_{flag}"
    cfg = DemoConfig(n_episodes=2, scenario=scenario, layouts=1, controller="pd", nearby_every=0)
    summary = recorder.record_demos(cfg, tmp_path / "demos", progress=False)
    assert summary["demos"] == 2 and summary["demos_missing"] == []
    layout = sc.random_layout(0, **{flag: True})
    for episode in ds.load_dataset(tmp_path / "demos"):
        assert episode.metadata["scenario"] == layout.name == f"{scenario}_0" and episode.metadata["success"]
    with pytest.raises(ValueError, match=rf"DemoConfig.scenario = '{scenario}' but the env flies scenario "
                                         r"'randomised'"):
        recorder.record_demos(cfg, tmp_path / "other", env=recorder.make_env(
            "pd", cfg.fog_density, cfg.noise, recorder.demo_env_config(DemoConfig(scenario="randomised"))),
            progress=False)


def test_the_gaps_variant_trains_on_its_own_demos_and_the_colours_trunk(monkeypatch):
    """``--colours --gaps``: the colour layouts with a third goal area between two obstacles, from demos
    recorded in them and the colours' trunk (the same imagery), which it never pretrains again."""
    from paper_repro.agents.high_level import pretrain
    from paper_repro.experiments import randomised_hl

    assert randomised_hl.scenes(0, colours=True, gaps=True) == "randomised_colours_gaps"
    assert randomised_hl.shipped_name(0, seed=2, colours=True, gaps=True) == "hl_rlpd_randomised_colours_gaps_seed2"
    assert randomised_hl.demo_config(0, colours=True, gaps=True).scenario == "randomised_colours_gaps"
    hl = randomised_hl.train_config(0, colours=True, gaps=True)
    assert hl.env.scenario == "randomised_colours_gaps"
    assert hl.env.goal_areas == sc.LAYOUT_GOAL_AREAS + (sc.GAP_GOAL_AREA,)
    for flags in ({}, {"colours": True, "plus_training": True}, {"boxes": True}):
        with pytest.raises(ConfigError, match=r"gaps without colours, or with plus_training, is not allowed"):
            randomised_hl.scenes(0, gaps=True, **flags)
    with pytest.raises(ConfigError, match=r"fresh_trunk with gaps is not allowed: the gap layouts' run borrows the "
                                          r"colour layouts' trunk; pretrain it again with train-hl-randomised "
                                          r"--colours --fresh-trunk"):
        randomised_hl.run(0, fresh_trunk=True, colours=True, gaps=True, demo_env=object(), env=object(),
                          progress=False)

    calls = _stub_pipeline(monkeypatch)
    trunk = pretrain.randomised_output_path("randomised_colours")
    demos = randomised_hl.paths.demos_dir() / "expert_demos_randomised_colours_gaps"
    for seed in (0, 1):
        calls.clear()
        with _pretrained_trunk_at(trunk):
            randomised_hl.run(0, fresh=True, colours=True, gaps=True, seed=seed, demo_env=object(), env=object(),
                              progress=False)
        shipped = "hl_rlpd_randomised_colours_gaps" + (f"_seed{seed}" if seed else "")
        assert calls == [("demos", "randomised_colours_gaps", demos, not seed),
                         ("train", "randomised_colours_gaps", True, demos, trunk), ("ship", shipped)]


def test_expert_demos_on_the_gap_layouts_cycle_through_three_areas(tmp_path):
    cfg = DemoConfig(n_episodes=3, scenario="randomised_colours_gaps", layouts=1, controller="pd", nearby_every=0)
    assert recorder.demo_areas(cfg) == sc.LAYOUT_GOAL_AREAS + (sc.GAP_GOAL_AREA,)
    assert recorder.demo_env_config(cfg).goal_areas == recorder.demo_areas(cfg)
    summary = recorder.record_demos(cfg, tmp_path / "demos", progress=False)
    assert summary["demos"] == 3 and summary["demos_missing"] == []
    layout = sc.random_layout(0, colours=True, gaps=True)
    episodes = ds.load_dataset(tmp_path / "demos")
    assert [e.metadata["goal_area"] for e in episodes] == ["behind_first", "behind_second", "between"]
    for episode in episodes:
        assert episode.metadata["scenario"] == layout.name and episode.metadata["success"]
    goal = np.asarray(episodes[2].metadata["goal"])[:3]
    gap = layout.goal_area(sc.GAP_GOAL_AREA)
    assert np.all(np.abs(goal - np.asarray(gap.center)) <= np.asarray(gap.half_extents) + 1e-9)

"""``train-hl --demos expert|human|mixed``: which demos HL training learns from, and clear errors."""

from __future__ import annotations

import pytest
from test_demos import synthetic_episode

from paper_repro import cli
from paper_repro.config import ConfigError
from paper_repro.demos import dataset as ds
from paper_repro.demos import selection


@pytest.fixture(autouse=True)
def private_root(tmp_path, monkeypatch):
    monkeypatch.setenv("PAPER_REPRO_ROOT", str(tmp_path / "root"))


def human_episode(seed: int, success: bool = True) -> ds.Episode:
    episode = synthetic_episode(2, seed=seed, source="human")
    return ds.Episode(episode.observations, episode.actions, episode.rewards, episode.terminated,
                      episode.truncated, {**episode.metadata, "success": success}, episode.poses)


def test_expert_human_and_mixed_pick_their_folders():
    ds.save_dataset(ds.default_demo_path(), [synthetic_episode(3, seed=s) for s in range(2)])
    ds.save_dataset(ds.default_human_path(), [human_episode(7), human_episode(8, success=False)])
    assert ds.default_human_path().parent == ds.default_demo_path().parent  # side by side
    for choice, expected in ((None, {"expert": 2}), ("expert", {"expert": 2}), ("human", {"human": 1}),
                             ("mixed", {"expert": 2, "human": 1})):
        episodes, info = selection.load(choice)
        assert info["by_source"] == expected and len(episodes) == sum(expected.values()), choice
        assert all(e.success for e in episodes)
    assert selection.load(ds.default_human_path())[1]["episodes"] == 1  # a folder still works


def test_missing_or_unusable_demos_are_clear_errors():
    with pytest.raises(selection.DemoSelectionError, match="human demonstrations .* do not exist.*make teleop"):
        selection.load("human")
    ds.save_dataset(ds.default_demo_path(), [synthetic_episode(3)])
    with pytest.raises(selection.DemoSelectionError, match="--demos mixed: the human"):
        selection.load("mixed")  # half a mix is not a mix
    ds.save_dataset(ds.default_human_path(), [human_episode(1, success=False)])
    with pytest.raises(selection.DemoSelectionError, match="empty of successes"):
        selection.load("human")


def test_train_hl_command_reports_missing_human_demos(capsys):
    with pytest.raises(SystemExit, match="train-hl: --demos human: the human demonstrations"):
        cli.main(["train-hl", "--demos", "human"])


def test_a_resumed_run_refuses_other_demos():
    selection.check_same({"selection": "expert"}, None)  # no --demos: the run's own
    selection.check_same({"selection": "mixed"}, "mixed")
    selection.check_same({"path": "old/run"}, "human")  # a run from before the choice existed
    with pytest.raises(ConfigError, match="'expert'; --demos human would change them: pass --fresh"):
        selection.check_same({"selection": "expert"}, "human")


def test_a_list_of_folders_is_their_episodes_in_one_list():
    first, second = ds.default_demo_path(), ds.default_demo_path().parent / "other_demos"
    ds.save_dataset(first, [synthetic_episode(3, seed=s) for s in range(2)])
    ds.save_dataset(second, [synthetic_episode(2, seed=5)])
    episodes, info = selection.load([first, second])
    assert len(episodes) == 3 and info["episodes"] == 3
    assert info["selection"] == f"{first} + {second}" and info["path"] == f"{first}, {second}"
    selection.check_same(info, [first, second])  # a resumed run: the same list
    with pytest.raises(ConfigError, match="would change them"):
        selection.check_same(info, [first])
    with pytest.raises(selection.DemoSelectionError, match=r"--demos .*other_demos.*: the path 3 demonstrations at "
                                                           r".*missing do not exist"):
        selection.load([first, second, second.parent / "missing"])
    with pytest.raises(selection.DemoSelectionError, match="an empty list of demo folders"):
        selection.load([])

"""The HL success tables' protocols (``config.protocols``) and their shared code (``success_tables``).

The three tables are peers on one protocol: the same goals (one seed, area ``k`` of
``AREA_ORDER`` from ``seed + 1000 k``), conditions and episode counts from config, bad values
refused before any episode runs.
"""

from __future__ import annotations

import pytest

from paper_repro import config, scenario
from paper_repro.config import FOG_PROTOCOL, NOISE_PROTOCOL, TESTS_PROTOCOL, ConfigError, SuccessTableProtocol
from paper_repro.experiments import success_tables, table_fog, table_noise, table_tests


def test_the_goal_areas_come_from_the_scenario():
    assert config.AREA_ORDER == tuple(a.name for a in scenario.TRAINING.goal_areas)
    assert success_tables.SEEN == tuple(a.name for a in scenario.TRAINING.goal_areas if a.seen)
    assert success_tables.UNSEEN == tuple(a.name for a in scenario.TRAINING.goal_areas if not a.seen)
    assert config.HighLevelEnvConfig().goal_areas == config.DemoConfig().goal_areas == success_tables.SEEN
    # the paper's unseen columns are labelled by the obstacle of the seen area above them
    assert [success_tables.COLUMN[a] for a in success_tables.UNSEEN] == \
        [success_tables.COLUMN[a] for a in success_tables.SEEN]


def test_each_table_runs_its_own_protocol_from_config():
    assert (table_tests.PROTOCOL, table_noise.PROTOCOL, table_fog.PROTOCOL) == \
        (TESTS_PROTOCOL, NOISE_PROTOCOL, FOG_PROTOCOL)
    assert len({TESTS_PROTOCOL.seed, NOISE_PROTOCOL.seed, FOG_PROTOCOL.seed}) == 1  # the same goals everywhere
    assert TESTS_PROTOCOL.describe() == {"fog_density": 0.03, "noise": "none", "episodes_per_area": 1}  # smoke
    assert NOISE_PROTOCOL.noise == "paper" and FOG_PROTOCOL.fog_density == 0.1


def test_paper_scale_counts_are_the_papers(monkeypatch):
    monkeypatch.setenv(config.SCALE_ENV_VAR, "paper")
    assert NOISE_PROTOCOL.episodes() == {area: 20 for area in config.AREA_ORDER}
    fog = FOG_PROTOCOL.episodes()
    assert [fog[a] for a in config.AREA_ORDER] == [22, 22, 22, 20, 22, 20]  # x/22 where the paper reports it
    assert FOG_PROTOCOL.describe()["episodes_per_area"] == fog


def test_episode_seeds_are_the_same_goals_in_every_condition():
    specs = success_tables.hl_episodes({"behind_cone": 2, "far_behind_cone": 1}, seed=FOG_PROTOCOL.seed, record="x")
    assert [(s.goal_area, s.index, s.seed, s.recording) for s in specs] == [
        ("behind_cone", 0, 71_000, "x_behind_cone"), ("behind_cone", 1, 71_001, None),
        ("far_behind_cone", 0, 74_000, "x_far_behind_cone")]
    with pytest.raises(ValueError, match="'nowhere'.*known"):
        success_tables.hl_episodes({"nowhere": 1})


@pytest.mark.parametrize("bad, message", [
    ({"noise": "loud"}, r"noise = 'loud'.*none, paper, paper_no_sonar"),
    ({"fog_density": -1.0}, r"fog_density = -1.0"),
    ({"episodes_per_area": 0}, r"episodes_per_area = 0"),
    ({"episodes_per_area": {"near_cube": 2, "atlantis": 1}}, r"episodes_per_area = .*goal areas of near_cube"),
    ({"episodes_per_area": {"near_cube": 0}}, r"at least 1 episode"),
    ({"seed": -3}, r"seed = -3"),
])
def test_a_bad_protocol_is_refused_naming_the_value(bad, message):
    with pytest.raises(ConfigError, match=message):
        SuccessTableProtocol(**bad)

"""The scale switch and the validation helpers give one-line errors naming value and rule."""

from __future__ import annotations

import dataclasses

import pytest

from paper_repro import config
from paper_repro.config import ConfigError


@dataclasses.dataclass(frozen=True)
class Throwaway:
    """A small config shaped like the kit's: validated in __post_init__."""

    episodes: int = 20
    learning_rate: float = 3e-4
    algorithm: str = "sac"
    goal: tuple[float, ...] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        config.check_number(self, "episodes", low=1, integer=True)
        config.check_number(self, "learning_rate", low=0, high=1, low_open=True)
        config.check_choice(self, "algorithm", ("sac", "rlpd"))
        config.check_shape(self, "goal", 3)


def test_default_scale_is_paper(monkeypatch):
    monkeypatch.delenv(config.SCALE_ENV_VAR, raising=False)
    assert config.scale() == "paper"
    assert not config.is_smoke()


@pytest.mark.parametrize("value", ["smoke", "paper", " Smoke "])
def test_known_scales(monkeypatch, value):
    monkeypatch.setenv(config.SCALE_ENV_VAR, value)
    assert config.scale() == value.strip().lower()


def test_bad_scale_is_a_one_line_error_naming_value_and_allowed(monkeypatch):
    monkeypatch.setenv(config.SCALE_ENV_VAR, "huge")
    with pytest.raises(ConfigError) as raised:
        config.scale()
    message = str(raised.value)
    assert "\n" not in message
    assert "PAPER_REPRO_SCALE" in message and "'huge'" in message
    assert "smoke" in message and "paper" in message


def test_by_scale_picks_by_the_switch(monkeypatch):
    monkeypatch.setenv(config.SCALE_ENV_VAR, "smoke")
    assert config.by_scale(smoke=2, paper=20) == 2
    monkeypatch.setenv(config.SCALE_ENV_VAR, "paper")
    assert config.by_scale(smoke=2, paper=20) == 20


def test_valid_config_constructs():
    assert Throwaway(episodes=5).episodes == 5


@pytest.mark.parametrize(
    ("change", "field", "shown", "rule"),
    [
        ({"episodes": 0}, "episodes", "0", ">= 1"),
        ({"episodes": 2.5}, "episodes", "2.5", "must be an integer"),
        ({"episodes": True}, "episodes", "True", "must be an integer"),
        ({"learning_rate": 0.0}, "learning_rate", "0.0", "> 0"),
        ({"learning_rate": float("nan")}, "learning_rate", "nan", "must be a number"),
        ({"algorithm": "ppo"}, "algorithm", "'ppo'", "allowed: 'sac', 'rlpd'"),
        ({"goal": (1.0, 2.0)}, "goal", "(1.0, 2.0)", "sequence of 3 finite numbers"),
    ],
)
def test_bad_value_names_class_field_value_and_rule(change, field, shown, rule):
    with pytest.raises(ConfigError) as raised:
        Throwaway(**change)
    message = str(raised.value)
    assert "\n" not in message
    assert f"Throwaway.{field} = {shown}" in message
    assert rule in message


def test_config_error_is_a_value_error():
    assert issubclass(ConfigError, ValueError)

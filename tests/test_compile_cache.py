"""JAX's persistent compilation cache (paper_repro/compile_cache.py): where it lives, that it is one
folder per machine, that it leaves a user's own choice alone, and that a program loaded from it
gives the numbers a fresh compile gives, bit for bit, in fresh processes."""

from __future__ import annotations

import pytest

from paper_repro import compile_cache, info
from paper_repro.agents.high_level.benchmarks import first_calls as _probe  # a digest, cache hits, timings


def test_a_program_loaded_from_the_cache_gives_the_numbers_of_a_fresh_compile(tmp_path):
    fresh = _probe(compile_cache.OFF)
    cold = _probe(str(tmp_path))  # compiles, and writes the cache
    entries = sorted(p.name for p in tmp_path.rglob("*-cache"))
    warm = _probe(str(tmp_path))  # loads from it
    assert fresh["cache_hits"] == 0
    assert entries, "the cold run wrote nothing to the cache"
    assert {p.parent for p in tmp_path.rglob("*-cache")} == {tmp_path / compile_cache.machine_key()}
    # Every program the cold run wrote is loaded, not compiled again. (The warm run may still write
    # a program the cold run did not: one whose compile time crossed the cache's threshold this time.)
    assert warm["cache_hits"] >= len(entries), "the warm run compiled again what the cold run cached"
    assert set(entries) <= {p.name for p in tmp_path.rglob("*-cache")}
    assert fresh["digest"] == cold["digest"] == warm["digest"]


def test_an_entry_a_kill_cut_short_is_compiled_again(tmp_path):
    first = _probe(str(tmp_path))
    entries = list(tmp_path.rglob("*-cache"))
    assert entries
    for entry in entries:  # as a kill in the middle of writing them would leave them
        entry.write_bytes(entry.read_bytes()[: entry.stat().st_size // 2])
    again = _probe(str(tmp_path))
    assert again["digest"] == first["digest"]


def test_the_cache_folder_follows_the_setting(monkeypatch, tmp_path):
    monkeypatch.setenv(compile_cache.ENV_VAR, str(tmp_path / "mine"))
    assert compile_cache.cache_dir() == tmp_path / "mine" / compile_cache.machine_key()
    monkeypatch.setenv(compile_cache.ENV_VAR, "OFF")
    assert compile_cache.cache_root() is None and compile_cache.cache_dir() is None
    monkeypatch.delenv(compile_cache.ENV_VAR)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert compile_cache.cache_root() == tmp_path / "xdg" / "paper_repro" / "jax"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert compile_cache.cache_root() == tmp_path / "home" / ".cache" / "paper_repro" / "jax"


def test_another_machine_or_jaxlib_gets_a_folder_of_its_own(monkeypatch):
    here = info.numerics()
    key = compile_cache.machine_key()
    assert key == compile_cache.machine_key() and len(key) == 16
    other_cpu = {**here, "vector_flags": [*here["vector_flags"], "avx512f"]}
    monkeypatch.setattr(info, "numerics", lambda: other_cpu)
    assert compile_cache.machine_key() != key
    other_jaxlib = {**here, "versions": {**here["versions"], "jaxlib": "0.0.1"}}
    monkeypatch.setattr(info, "numerics", lambda: other_jaxlib)
    assert compile_cache.machine_key() != key


def test_a_cache_folder_the_user_chose_is_left_alone(monkeypatch, tmp_path):
    monkeypatch.setenv(compile_cache.ENV_VAR, str(tmp_path / "ours"))
    monkeypatch.delenv("JAX_COMPILATION_CACHE_DIR", raising=False)
    assert compile_cache.chosen_folder() == tmp_path / "ours" / compile_cache.machine_key()
    assert compile_cache.chosen_folder(jax_folder=str(tmp_path / "set in jax.config")) is None
    monkeypatch.setenv("JAX_COMPILATION_CACHE_DIR", str(tmp_path / "theirs"))
    assert compile_cache.chosen_folder() is None


@pytest.mark.parametrize("value", ["off", "Off", " OFF "])
def test_off_turns_the_cache_off(monkeypatch, value):
    monkeypatch.delenv("JAX_COMPILATION_CACHE_DIR", raising=False)
    monkeypatch.setenv(compile_cache.ENV_VAR, value)
    assert compile_cache.chosen_folder() is None


def test_jax_is_pointed_at_a_folder_only_when_it_can_be_made(tmp_path):
    settings: dict = {}
    folder = tmp_path / "cache" / "key"
    assert compile_cache.point_jax_at(folder, settings.__setitem__) == folder and folder.is_dir()
    assert settings == {"jax_compilation_cache_dir": str(folder),
                        "jax_persistent_cache_min_compile_time_secs": compile_cache.MIN_COMPILE_SECONDS,
                        "jax_compilation_cache_max_size": compile_cache.MAX_BYTES}
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    untouched: dict = {}
    with pytest.warns(UserWarning, match=r"a_file/cache cannot be made.*PAPER_REPRO_JAX_CACHE"):
        assert compile_cache.point_jax_at(blocker / "cache", untouched.__setitem__) is None
    assert compile_cache.point_jax_at(None, untouched.__setitem__) is None
    assert untouched == {}

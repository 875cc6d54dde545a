"""Every output location comes from ``paths``, under PAPER_REPRO_ROOT, created on demand, keyed by
scale: paper-scale outputs under the root, any other scale under ``build/<scale>/``."""

from __future__ import annotations

import pytest

from paper_repro import paths

SCALED_DIRS = (
    ("checkpoints_dir", "data/checkpoints"),
    ("results_dir", "data/results"),
    ("demos_dir", "data/demos"),
    ("runs_dir", "data/runs"),
    ("figures_dir", "figures"),
    ("tables_dir", "figures"),
)
OUTPUT_DIRS = (
    ("build_dir", "build"),
    ("recordings_dir", "build/recordings"),
    ("notebook_outputs_dir", "build/notebooks"),
)


@pytest.fixture()
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    return tmp_path


def test_root_follows_the_override(root):
    assert paths.root() == root.resolve()


@pytest.mark.parametrize(("function", "relative"), OUTPUT_DIRS)
def test_output_dirs_are_created_on_demand_under_the_root(root, function, relative):
    expected = root.resolve() / relative
    assert not expected.exists()
    assert getattr(paths, function)() == expected
    assert expected.is_dir()


@pytest.mark.parametrize(("function", "relative"), SCALED_DIRS)
def test_paper_scale_outputs_go_to_the_root(root, monkeypatch, function, relative):
    monkeypatch.setenv("PAPER_REPRO_SCALE", "paper")
    assert getattr(paths, function)() == root.resolve() / relative


@pytest.mark.parametrize(("function", "relative"), SCALED_DIRS)
def test_smoke_outputs_go_under_build_smoke_never_over_the_committed_ones(root, monkeypatch, function, relative):
    monkeypatch.setenv("PAPER_REPRO_SCALE", "smoke")
    expected = root.resolve() / "build" / "smoke" / relative
    assert getattr(paths, function)() == expected and expected.is_dir()
    assert not (root / relative).exists()


def test_readme_of_a_smoke_run_is_not_the_checkouts(root, monkeypatch):
    monkeypatch.setenv("PAPER_REPRO_SCALE", "smoke")
    assert paths.readme_path() == root.resolve() / "build" / "smoke" / "README.md"
    monkeypatch.setenv("PAPER_REPRO_SCALE", "paper")
    assert paths.readme_path() == root.resolve() / "README.md"


def test_a_bad_scale_fails_before_any_folder_is_made(root, monkeypatch):
    from paper_repro.config import ConfigError

    monkeypatch.setenv("PAPER_REPRO_SCALE", "bogus")
    with pytest.raises(ConfigError, match="bogus"):
        paths.figures_dir()
    assert list(root.iterdir()) == []


def test_benchmarks_file_lives_in_build(root):
    assert paths.benchmarks_path() == root.resolve() / "build" / "benchmarks.json"


def test_run_dir_is_a_named_folder_under_runs(root):
    assert paths.run_dir("ll_sac_her_seed0") == paths.runs_dir() / "ll_sac_her_seed0"
    assert paths.run_dir("ll_sac_her_seed0").is_dir()


def test_run_dir_may_nest_plain_folders(root):
    """The sweep keeps its runs together: ``data/runs/sweep/ll_seed1``."""
    assert paths.run_dir("sweep/ll_seed1") == paths.runs_dir() / "sweep" / "ll_seed1"


@pytest.mark.parametrize("name", ["", "../escape", "a/../b", "/abs", "a//b", "a/.hidden", ".hidden"])
def test_run_dir_rejects_names_that_leave_runs(root, name):
    with pytest.raises(ValueError):
        paths.run_dir(name)


def test_source_locations_ignore_the_override(root):
    """Shipped data and notebooks are read from the checkout, wherever outputs go."""
    assert paths.notebooks_dir() == paths.PACKAGE_DIR.parent / "notebooks"
    assert paths.shipped_data_dir() == paths.PACKAGE_DIR.parent / "data"
    assert root not in paths.notebooks_dir().parents


def test_shipped_artifacts_are_found_from_a_temporary_root(monkeypatch, tmp_path):
    """Outputs go to the root, but shipped data is still read from the checkout."""
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    shipped = paths.shipped_data_dir() / "checkpoints"
    assert paths.shipped("checkpoints") == shipped
    assert paths.shipped("checkpoints/does-not-exist") == paths.data_dir() / "checkpoints" / "does-not-exist"
    retrained = tmp_path / "data" / "checkpoints"
    retrained.mkdir(parents=True)
    assert paths.shipped("checkpoints") == retrained  # a retrained artifact under the root wins
    this_scale = paths.checkpoints_dir()
    assert paths.shipped("checkpoints") == this_scale  # and one retrained at this scale wins over both


def test_portable_paths_are_relative_inside_the_root_or_checkout(root, tmp_path_factory):
    assert paths.portable(paths.root() / "data/checkpoints/ll_sac_her") == "data/checkpoints/ll_sac_her"
    assert paths.portable(paths.shipped_data_dir() / "checkpoints") == "data/checkpoints"
    outside = tmp_path_factory.mktemp("elsewhere") / "file.json"
    assert paths.portable(outside) == str(outside.resolve())

"""Every output location comes from ``paths``, under PAPER_REPRO_ROOT, created on demand."""

from __future__ import annotations

import pytest

from paper_repro import paths

OUTPUT_DIRS = (
    ("checkpoints_dir", "data/checkpoints"),
    ("results_dir", "data/results"),
    ("demos_dir", "data/demos"),
    ("runs_dir", "data/runs"),
    ("figures_dir", "figures"),
    ("tables_dir", "figures"),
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


def test_benchmarks_file_lives_in_build(root):
    assert paths.benchmarks_path() == root.resolve() / "build" / "benchmarks.json"


def test_run_dir_is_a_named_folder_under_runs(root):
    assert paths.run_dir("ll_sac_her_seed0") == root.resolve() / "data/runs/ll_sac_her_seed0"
    assert paths.run_dir("ll_sac_her_seed0").is_dir()


@pytest.mark.parametrize("name", ["", "../escape", "a/b", ".hidden"])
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
    assert paths.shipped("checkpoints/does-not-exist") == tmp_path / "data" / "checkpoints" / "does-not-exist"
    retrained = tmp_path / "data" / "checkpoints"
    retrained.mkdir(parents=True)
    assert paths.shipped("checkpoints") == retrained  # a retrained artifact under the root wins


def test_portable_paths_are_relative_inside_the_root_or_checkout(root, tmp_path_factory):
    assert paths.portable(paths.checkpoints_dir() / "ll_sac_her") == "data/checkpoints/ll_sac_her"
    assert paths.portable(paths.shipped_data_dir() / "checkpoints") == "data/checkpoints"
    outside = tmp_path_factory.mktemp("elsewhere") / "file.json"
    assert paths.portable(outside) == str(outside.resolve())

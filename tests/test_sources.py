"""The import closure that keys table-generalisation's cached records (``paper_repro.sources``)."""

from paper_repro import paths, sources


def _package(tmp_path, monkeypatch, files):
    package = tmp_path / "paper_repro"
    for name, text in {"__init__.py": "", **files}.items():
        (package / name).parent.mkdir(parents=True, exist_ok=True)
        (package / name).write_text(text)
    monkeypatch.setattr(paths, "PACKAGE_DIR", package)
    return package


FILES = {
    "episode.py": "from paper_repro import physics\n\ndef run():\n    from paper_repro.sub import lazy  # inside a function\n",
    "physics.py": "from . import constants\n",  # relative
    "constants.py": "G = 9.81\n",
    "sub/__init__.py": "",
    "sub/lazy.py": "ENTRY = 'paper_repro.named:function'  # a registry's target string\n",
    "named.py": "",
    "writer.py": "from paper_repro import episode  # imports the episode, is not imported by it\n",
}


def test_the_closure_follows_every_kind_of_import_and_only_those(tmp_path, monkeypatch):
    package = _package(tmp_path, monkeypatch, FILES)
    found = {p.relative_to(package.resolve()).as_posix() for p in sources.closure(package / "episode.py")}
    assert found == {"__init__.py", "episode.py", "physics.py", "constants.py", "sub/__init__.py", "sub/lazy.py",
                     "named.py"}


def test_the_digest_changes_with_a_file_of_the_closure_and_not_with_another(tmp_path, monkeypatch):
    package = _package(tmp_path, monkeypatch, FILES)
    first = sources.digest(package / "episode.py")
    assert sources.digest(package / "episode.py") == first
    (package / "writer.py").write_text("# rewritten\n")
    assert sources.digest(package / "episode.py") == first
    (package / "constants.py").write_text("G = 9.80665\n")
    assert sources.digest(package / "episode.py") != first


def test_the_kits_episode_closure_holds_the_simulator_and_not_the_readme():
    closure = {p.relative_to(paths.PACKAGE_DIR).as_posix()
               for p in sources.closure(paths.PACKAGE_DIR / "experiments" / "table_generalisation.py")}
    assert {"sim/sonar.py", "sim/hydrodynamics.py", "envs/high_level.py", "control/learned.py", "scenario.py",
            "planning/rrt_star.py"} <= closure
    assert not closure & {"experiments/readme_results.py", "cli.py", "report/readme.py"}

"""No matplotlib anywhere: every module of the kit imports with matplotlib made unimportable."""

from __future__ import annotations

import importlib.metadata
import subprocess
import sys

from packaging.requirements import Requirement

# Runs in a fresh interpreter so that nothing imported by the test session hides an import.
IMPORT_EVERYTHING = r"""
import importlib, importlib.abc, pkgutil, sys, traceback

class NoMatplotlib(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(f"matplotlib is banned from the kit (import of {name!r})")
        return None

sys.meta_path.insert(0, NoMatplotlib())
import paper_repro

failures, imported = [], []
def on_error(name):
    failures.append((name, traceback.format_exc()))

for module in pkgutil.walk_packages(paper_repro.__path__, "paper_repro.", onerror=on_error):
    try:
        importlib.import_module(module.name)
        imported.append(module.name)
    except BaseException:
        failures.append((module.name, traceback.format_exc()))

leaked = sorted(name for name in sys.modules if name.split(".")[0] == "matplotlib")
print(f"imported {len(imported)} modules")
for name, error in failures:
    print(f"FAILED {name}\n{error}")
if leaked:
    print(f"matplotlib modules loaded: {leaked}")
sys.exit(1 if failures or leaked else 0)
"""


def test_every_module_imports_without_matplotlib():
    result = subprocess.run([sys.executable, "-c", IMPORT_EVERYTHING],
                            capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "imported " in result.stdout


def test_the_banned_import_really_is_banned():
    """The finder itself works: a direct ``import matplotlib`` fails under it."""
    probe = IMPORT_EVERYTHING.split("import paper_repro")[0] + (
        "try:\n    import matplotlib\nexcept ImportError as e:\n    print('blocked', e)\n")
    result = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert "blocked matplotlib is banned" in result.stdout, result.stdout + result.stderr


def test_matplotlib_is_not_a_requirement_of_the_kit():
    requirements = importlib.metadata.requires("paper_repro") or []
    names = {Requirement(line).name.lower() for line in requirements}
    assert names, "paper_repro's metadata lists no requirements: is it installed?"
    assert "matplotlib" not in names

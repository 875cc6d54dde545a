"""Imports point down the layers of ``paper_repro.layers`` and never go round in a cycle.

Every module's imports are read with ``ast`` (function-level ones too), so this runs in a blink
and imports nothing of the kit's heavy parts.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from paper_repro import layers

PACKAGE_DIR = Path(layers.__file__).parent


@pytest.fixture(scope="module")
def found() -> list[layers.Import]:
    return layers.imports(PACKAGE_DIR)


def test_every_module_has_a_layer():
    for module in layers.module_files(PACKAGE_DIR):
        layers.layer_of(module)  # raises, naming the module and where to add it


def test_no_upward_imports(found):
    bad = layers.upward(found)
    assert not bad, "imports that point up a layer (paper_repro/layers.py):\n" + "\n".join(map(layers.describe, bad))


def test_no_import_cycles(found):
    bad = layers.cycles(found)
    lines = [f"cycle {' <-> '.join(group)}:\n  " + "\n  ".join(map(layers.describe, layers.cycle_imports(found, group)))
             for group in bad]
    assert not bad, "import cycles between modules:\n" + "\n".join(lines)


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    root = tmp_path / "paper_repro"
    for name, text in {"__init__.py": "", **files}.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root


def test_an_upward_import_is_named_with_its_line(tmp_path):
    root = _package(tmp_path, {
        "sim/__init__.py": "",
        "sim/auv.py": "import numpy\n\n\ndef step():\n    from paper_repro.control.pd import PDController\n",
        "control/__init__.py": "",
        "control/pd.py": "from paper_repro.sim import auv\nfrom . import mixing\n",
        "control/mixing.py": "",
    })
    found = layers.imports(root)
    assert [layers.describe(item) for item in layers.upward(found)] == [
        "paper_repro.sim.auv:5 imports paper_repro.control.pd (sim -> control)"]
    assert layers.Import("paper_repro.control.pd", 2, "paper_repro.control.mixing") in found  # relative import


def test_a_cycle_is_found_within_a_layer(tmp_path):
    root = _package(tmp_path, {
        "planning/__init__.py": "",
        "planning/a.py": "from paper_repro.planning import b\n",
        "planning/b.py": "def f():\n    import paper_repro.demos.c\n",
        "demos/__init__.py": "",
        "demos/c.py": "from paper_repro.planning.a import thing\n",
    })
    found = layers.imports(root)
    assert layers.upward(found) == []
    assert layers.cycles(found) == [["paper_repro.demos.c", "paper_repro.planning.a", "paper_repro.planning.b"]]


def test_an_unplaced_module_is_an_error():
    with pytest.raises(ValueError, match="'newthing'.*LAYERS"):
        layers.layer_of("paper_repro.newthing.x")
    with pytest.raises(ValueError, match="not a module of paper_repro"):
        layers.layer_of("numpy.linalg")

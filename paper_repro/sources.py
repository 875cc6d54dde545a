"""The kit's source files that one module depends on, and a hash of them.

A cache of evaluation records is valid only while the code that produced them is unchanged. Hashing
every file of the package throws a cache away for an edit to a README writer; hashing the module's
static import closure keeps it for edits that cannot change an episode. The closure follows every
``import paper_repro...`` and ``from paper_repro... import`` in a file (also those inside functions),
relative imports, the packages' ``__init__`` files, and "paper_repro.module[:function]" strings (the
registries' way of naming code, ``paper_repro.targets``), so it over-approximates what can run.
"""

from __future__ import annotations

import ast
import hashlib
import re
from pathlib import Path

from paper_repro import paths

PACKAGE = "paper_repro"
_NAMED = re.compile(r"^paper_repro(\.[A-Za-z_][A-Za-z0-9_]*)+(:[A-Za-z_][A-Za-z0-9_]*)?$")


def module_file(module: str) -> Path | None:
    """The file of a kit module (``paper_repro.a.b``), None when it is not one (an attribute, another package)."""
    parts = module.split(".")
    if parts[0] != PACKAGE:
        return None
    base = paths.PACKAGE_DIR.joinpath(*parts[1:])
    for file in (base.with_suffix(".py"), base / "__init__.py"):
        if file.is_file():
            return file
    return None


def module_name(file: Path) -> str:
    rel = Path(file).resolve().relative_to(paths.PACKAGE_DIR.resolve()).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join((PACKAGE, *parts))


def imported(file: Path) -> set[str]:
    """The kit modules (and ``module.attribute`` candidates) a file names."""
    name = module_name(file)
    package = name if Path(file).name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(Path(file).read_text(encoding="utf-8"), filename=str(file))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[:len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            found |= {base} | {f"{base}.{alias.name}" for alias in node.names}
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and _NAMED.match(node.value):
            found.add(node.value.partition(":")[0])
    return {module for module in found if module.split(".")[0] == PACKAGE}


def closure(file: Path) -> list[Path]:
    """Every kit file that ``file`` may import, directly or not (itself included), sorted."""
    seen: set[Path] = set()
    todo = [Path(file).resolve()]
    while todo:
        current = todo.pop()
        if current in seen:
            continue
        seen.add(current)
        parts = module_name(current).split(".")
        parents = [module_file(".".join(parts[:i])) for i in range(1, len(parts))]  # packages run their __init__
        todo += [f.resolve() for f in [*map(module_file, imported(current)), *parents] if f is not None]
    return sorted(seen)


def digest(file: Path) -> str:
    """A hash of the closure's paths and contents: it changes exactly when one of those files does."""
    hashed = hashlib.sha256()
    for source in closure(file):
        hashed.update(source.relative_to(paths.PACKAGE_DIR.resolve()).as_posix().encode())
        hashed.update(source.read_bytes())
    return hashed.hexdigest()

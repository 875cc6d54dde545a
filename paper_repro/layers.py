"""The kit's layers, lowest first: a module imports from its own layer or the layers below it.

Imports point down, so each layer can be read, tested and changed knowing only what is below it.
``tests/test_layers.py`` reads every module's imports with :mod:`ast` (top-level and
function-level imports alike, since a lazy import is still a dependency) and fails on an import
that points up and on any import cycle between modules. A new top-level module or package must be
placed here, or the test names it.

1. ``base``: the world layout and values every layer reads (``scenario``, ``config``, ``paths``,
   ``geometry``, ``version``) and small utilities with no kit logic (``atomic``, ``validate``,
   ``manifest``, ``runlock``, ``info``, ``rendering``, ``layers``, ``targets``, ``sources``,
   ``compile_cache``). ``benchmarks``
   is here too: it holds the ``Row`` type that every layer's benchmark module returns, and it
   reaches those modules only through "module:function" strings at run time.
2. ``report``: tables, OpenCV drawing, rerun recordings, statistics (``stats``; over seeds: ``seeds``). DESIGN.md draws the data flow
   as ``experiments -> report``: records flow from an experiment into a table. The imports go the
   other way: an experiment calls ``report.tables.write_table``, and ``report`` takes plain arrays
   and records and imports nothing above ``base``. Drawing is a library that whoever makes a
   picture calls (the HL trainer's episode recordings and the demo figures too), so it sits low.
3. ``sim``: the dm_control world and the vehicle, including its thruster mixing (``sim.mixing``;
   ``control.mixing`` re-exports it). The simulator never imports an env or a controller.
4. ``control``: controllers with ``act(ll_observation) -> action``. A controller maps arrays to
   arrays and needs no env; the HL env runs one for its LL steps, so ``control`` sits below
   ``envs`` (DESIGN.md lists it beside the agents; the code has always had it underneath).
5. ``envs``: the Gymnasium adapters and their registration.
6. ``users``: ``agents``, ``planning``, ``demos``: what trains in, plans over and records from
   the envs. They may import each other (the HL trainer selects demos, a demo route uses the
   planner's map); the cycle check keeps those arrows one-way.
7. ``experiments``: one module per paper table or figure (indexed in ``experiments/__init__.py``),
   the code several tables share beneath them (``success_tables``, ``trajectory_summary``,
   ``results``, ``parallel``), and the seed sweep (``sweep`` on Ray, ``sweep_trials``,
   ``sweep_report``), which calls the trainers and the tables' protocols.
8. ``entry``: the command line, the notebook runner and the package root, whose
   ``__init__`` registers the envs (by entry-point strings, so importing it stays cheap).

Importing ``paper_repro.x.y`` also runs ``paper_repro/__init__.py``; that implicit import is
Python's, not the module's, and is not counted (the root imports only ``rendering``, ``version``
and the env registration). Functions named in "module:function" strings (``targets``) are
imported at run time by their registry and are not counted either.
"""

from __future__ import annotations

import ast
from pathlib import Path
from typing import NamedTuple

PACKAGE = "paper_repro"

# Lowest first: (layer name, the top-level modules and packages below ``paper_repro`` it holds).
# "" is the package root, ``paper_repro/__init__.py``.
LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("scenario", "config", "paths", "geometry", "version", "atomic", "validate", "manifest",
              "runlock", "info", "rendering", "layers", "targets", "benchmarks", "sources",
              "compile_cache")),
    ("report", ("report",)),
    ("sim", ("sim",)),
    ("control", ("control",)),
    ("envs", ("envs",)),
    ("users", ("agents", "planning", "demos")),
    ("experiments", ("experiments",)),
    ("entry", ("notebooks", "cli", "__main__", "")),
)


class Import(NamedTuple):
    """One import statement's target inside the package: ``module`` imports ``target`` at ``line``."""

    module: str
    line: int
    target: str


def layer_of(module: str) -> int:
    """The index in ``LAYERS`` of a dotted ``paper_repro`` module name."""
    if module != PACKAGE and not module.startswith(PACKAGE + "."):
        raise ValueError(f"{module!r} is not a module of {PACKAGE}")
    top = module[len(PACKAGE) + 1:].partition(".")[0]
    for index, (_, members) in enumerate(LAYERS):
        if top in members:
            return index
    raise ValueError(f"module {module!r} is in no layer: add {top!r} to paper_repro.layers.LAYERS")


def layer_name(module: str) -> str:
    """The name of the layer a module belongs to."""
    return LAYERS[layer_of(module)][0]


def module_files(root: Path) -> dict[str, Path]:
    """Dotted module name -> source file, for every ``.py`` file of the package at ``root``."""
    modules = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        modules[".".join(parts)] = path
    return modules


def _absolute(module: str, is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute module name a (possibly relative) ``from ... import`` statement names."""
    if node.level == 0:
        return node.module or ""
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _known(name: str, modules: dict[str, Path]) -> str:
    """The longest prefix of a dotted name that is a module (``pkg.mod.attr`` -> ``pkg.mod``)."""
    while name not in modules:
        name = name.rpartition(".")[0]
    return name


def imports(root: Path) -> list[Import]:
    """Every import of a package module by a package module, function-level imports included."""
    modules = module_files(root)
    found = []
    for module, path in modules.items():
        is_package = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                source = _absolute(module, is_package, node)
                names = [f"{source}.{alias.name}" for alias in node.names]
            else:
                continue
            for name in names:
                if name == PACKAGE or name.startswith(PACKAGE + "."):
                    found.append(Import(module, node.lineno, _known(name, modules)))
    return sorted(set(found))


def upward(found: list[Import]) -> list[Import]:
    """The imports whose target sits in a higher layer than the importing module."""
    return [item for item in found if layer_of(item.target) > layer_of(item.module)]


def cycles(found: list[Import]) -> list[list[str]]:
    """Groups of modules that import each other, directly or around a loop (Tarjan's SCCs)."""
    graph: dict[str, set[str]] = {}
    for item in found:
        if item.target != item.module:
            graph.setdefault(item.module, set()).add(item.target)
            graph.setdefault(item.target, set())
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    groups: list[list[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for nxt in sorted(graph[node]):
            if nxt not in index:
                visit(nxt)
                low[node] = min(low[node], low[nxt])
            elif nxt in on_stack:
                low[node] = min(low[node], index[nxt])
        if low[node] == index[node]:
            group = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                group.append(member)
                if member == node:
                    break
            if len(group) > 1:
                groups.append(sorted(group))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return sorted(groups)


def cycle_imports(found: list[Import], group: list[str]) -> list[Import]:
    """The import statements that make up one cycle group."""
    members = set(group)
    return [item for item in found if item.module in members and item.target in members
            and item.module != item.target]


def describe(item: Import) -> str:
    """``module:line imports target (layer -> layer)``, for test failures and reports."""
    return (f"{item.module}:{item.line} imports {item.target} "
            f"({layer_name(item.module)} -> {layer_name(item.target)})")

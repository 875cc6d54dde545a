"""One reader for the kit's "module:function" strings: commands, reproduction steps, benchmarks.

Registries name the function to run as a string (``"paper_repro.experiments.table_ll:run"``) so
that listing them imports nothing heavy, and a registry low in the layers can name code above it.
This module splits such a string, tells whether its module exists without importing it, and
imports it; a malformed string is an error that names it.
"""

from __future__ import annotations

import importlib
import importlib.util
from types import ModuleType
from typing import Any, Callable

from paper_repro import paths


def split(target: str) -> tuple[str, str]:
    """``"package.module:function"`` -> ``("package.module", "function")``."""
    module, colon, function = target.partition(":") if isinstance(target, str) else ("", "", "")
    if not colon or not module or not function or ":" in function:
        raise ValueError(f"target {target!r} is not of the form 'package.module:function'")
    return module, function


def module_exists(module: str) -> bool:
    """Whether a module can be found, without importing it (kit modules: by their file)."""
    package, _, rest = module.partition(".")
    if package == "paper_repro" and rest:
        base = paths.PACKAGE_DIR.joinpath(*rest.split("."))
        return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()
    return importlib.util.find_spec(module) is not None


def exists(target: str) -> bool:
    """Whether a target's module exists (found by file; nothing is imported)."""
    return module_exists(split(target)[0])


def module_of(target: str) -> ModuleType:
    """Import a target's module."""
    return importlib.import_module(split(target)[0])


def resolve(target: str) -> Callable[..., Any]:
    """Import a target's module and return its function."""
    module, function = split(target)
    return getattr(importlib.import_module(module), function)

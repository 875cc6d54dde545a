"""JAX's persistent compilation cache, in one folder per machine.

Why: every process that runs the HL compiles the same XLA programs again. That is each start or
resume of ``train-hl``, each evaluation worker, and each test and notebook kernel. RLPD's update
takes about 14 s to compile here, the policy's trunks and heads a second or two. JAX can keep
compiled programs on disk and load them instead (``make bench ARGS=compile-cache`` times both).

One folder per machine: a compiled CPU program is machine code for one CPU's instruction set and
one jaxlib, and XLA refuses a program built for other CPU features. So the folder's name is a
digest of ``info.numerics()``: the dependency versions, the CPU architecture and its vector flags.
A checkout that moves to another machine, or a venv with another jaxlib, gets a folder of its own.
A program loaded from the cache is the program a fresh compile makes, so results are the same bit
for bit (``tests/test_compile_cache.py`` checks that in fresh processes). An entry that a kill
cut short is not loaded: JAX warns and compiles that program again.

Where: ``$PAPER_REPRO_JAX_CACHE`` when set (``off`` turns the cache off), else
``$XDG_CACHE_HOME/paper_repro/jax`` (``~/.cache`` by default). A ``JAX_COMPILATION_CACHE_DIR``
of the user's own, or a cache folder already set in ``jax.config``, wins: the kit then leaves
JAX's settings alone. The cache is trusted code, as JAX's documentation warns, so it lives in the
user's own cache folder, not in a shared one.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import warnings
from pathlib import Path
from typing import Any, Callable

from paper_repro import info

ENV_VAR = "PAPER_REPRO_JAX_CACHE"
OFF = "off"
MAX_BYTES = 2 * 1024**3  # least recently used entries go first beyond this (JAX's LRU, file-locked)
MIN_COMPILE_SECONDS = 0.1  # programs that compile faster than this are not worth a file

def machine_key() -> str:
    """A short digest of what a compiled program depends on besides its own code."""
    text = json.dumps(info.numerics(), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def cache_root() -> Path | None:
    """The folder that holds every machine's cache (None when ``PAPER_REPRO_JAX_CACHE=off``)."""
    chosen = os.environ.get(ENV_VAR, "").strip()
    if chosen.lower() == OFF:
        return None
    if chosen:
        return Path(chosen).expanduser()
    base = os.environ.get("XDG_CACHE_HOME", "").strip() or Path.home() / ".cache"
    return Path(base) / "paper_repro" / "jax"


def cache_dir() -> Path | None:
    """This machine's cache folder (None when the cache is off)."""
    root = cache_root()
    return None if root is None else root / machine_key()


def chosen_folder(jax_folder: str | None = None) -> Path | None:
    """The folder :func:`enable` points JAX at: None when the cache is off, or when the user chose
    JAX's folder themselves (``JAX_COMPILATION_CACHE_DIR``, or ``jax_folder``: one already set in
    ``jax.config``)."""
    if os.environ.get("JAX_COMPILATION_CACHE_DIR") or jax_folder:
        return None
    return cache_dir()


def point_jax_at(folder: Path | None, update: Callable[[str, Any], None]) -> Path | None:
    """Make ``folder`` and set JAX's cache options through ``update`` (``jax.config.update``); None,
    and nothing set, when there is no folder or it cannot be made (a read-only home, say: JAX then
    compiles as it always did)."""
    if folder is None:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        warnings.warn(f"JAX's compilation cache folder {folder} cannot be made ({error.strerror or error}): "
                      f"every program is compiled anew; set {ENV_VAR} to a writable folder, or to {OFF!r}",
                      stacklevel=2)
        return None
    update("jax_compilation_cache_dir", str(folder))
    update("jax_persistent_cache_min_compile_time_secs", MIN_COMPILE_SECONDS)
    update("jax_compilation_cache_max_size", MAX_BYTES)
    return folder


@functools.cache
def enable() -> Path | None:
    """Point JAX's persistent cache at this machine's folder, before the kit's first compile.

    Once per process; returns the folder in use, or None when the kit left JAX's cache alone
    (:func:`chosen_folder`, :func:`point_jax_at`)."""
    import jax

    return point_jax_at(chosen_folder(jax.config.jax_compilation_cache_dir), jax.config.update)

"""Checkpoint folders that survive any kill: built aside, swapped in by one rename, verified on load.

As in Orbax/Flax: a checkpoint is a folder built under a temporary name beside its target; its
last file is ``manifest.json`` (the step and the sha256 of every other file), then one
:func:`atomic.replace_dir` makes it the checkpoint. A kill at any instant leaves the previous
checkpoint or the new one; :func:`verify` refuses a folder whose files do not match its
manifest (truncated, missing, swapped), naming the file. Files that do not change between
checkpoints (replay-buffer chunks, the frozen trunk) are hard-linked from the previous one,
so a checkpoint costs only what changed.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
from pathlib import Path
from typing import Any, Iterator

from paper_repro import atomic
from paper_repro.validate import DataError, fail, read_json

MANIFEST = "manifest.json"


def sha256(path: str | Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and p.name != MANIFEST)


def write_manifest(folder: str | Path, step: int, **extra: Any) -> dict[str, Any]:
    """Hash every file under ``folder`` into its ``manifest.json`` (written last, atomically)."""
    folder = Path(folder)
    manifest = {"step": int(step), "files": {name: sha256(folder / name) for name in _files(folder)}, **extra}
    atomic.write_json(folder / MANIFEST, manifest, indent=1)
    return manifest


def verify(folder: str | Path, fix: str) -> dict[str, Any]:
    """The folder's manifest, after checking that every listed file exists with its sha256."""
    folder = Path(folder)
    manifest = read_json(folder / MANIFEST, {"step": int, "files": dict}, fix=fix)
    for name, digest in manifest["files"].items():
        path = folder / name
        if not path.is_file():
            raise fail(path, "listed in the checkpoint's manifest but missing", fix)
        if sha256(path) != digest:
            raise fail(path, "does not match the checkpoint's manifest (truncated or changed after the save)", fix)
    return manifest


def link_or_copy(source: str | Path, target: str | Path) -> Path:
    """``target`` as a hard link to ``source`` (a copy where links are not possible)."""
    source, target = Path(source), Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(source, target)
    except OSError:
        shutil.copy2(source, target)
    return target


def carry(previous: str | Path, folder: str | Path, relative: str) -> None:
    """Link ``previous/relative`` (a file or a folder's files) into ``folder``, if it exists.

    Writers replace files with ``os.replace`` (a new inode), so a later write into ``folder``
    never changes the previous checkpoint's linked copy.
    """
    source = Path(previous) / relative
    if source.is_file():
        link_or_copy(source, Path(folder) / relative)
    elif source.is_dir():
        for name in _files(source):
            link_or_copy(source / name, Path(folder) / relative / name)


@contextlib.contextmanager
def staged(target: str | Path, step: int, **extra: Any) -> Iterator[Path]:
    """``with staged(run / "checkpoint", step) as folder: write into folder`` -> on success the
    folder gets its manifest and becomes ``target`` in one rename; on any error (or a kill) the
    previous ``target`` stays as it was."""
    target = Path(target)
    atomic.recover_dir(target)
    for stale in target.parent.glob(f"{atomic.TEMP_MARK}{target.name}-*"):  # left by a killed save
        shutil.rmtree(stale, ignore_errors=True)
    with atomic.temporary_sibling(target, directory=True) as folder:
        yield folder
        write_manifest(folder, step, **extra)
        atomic.replace_dir(folder, target)


def load_verified(target: str | Path, fix: str) -> dict[str, Any] | None:
    """The manifest of checkpoint folder ``target`` once verified; None when there is none yet."""
    target = atomic.recover_dir(target)
    if not target.exists():
        return None
    if not (target / MANIFEST).exists():
        raise DataError(f"{target}: a checkpoint folder without {MANIFEST} (not written by this kit); {fix}")
    return verify(target, fix)

"""Atomic writes: every results file, table, figure and checkpoint of the kit goes through here.

A file is written to a temporary sibling (same folder, so same file system), flushed to disk,
then renamed over the target with ``os.replace``, which is atomic on POSIX and Windows. A
reader, or a run killed at any instant, therefore sees the old file or the new one, never a
truncated mix. A folder (a checkpoint) is built beside its target and swapped in the same way.
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Any, Iterator

TEMP_MARK = ".tmp-"  # temporary siblings start with this; never a real artifact


@contextlib.contextmanager
def temporary_sibling(path: str | Path, *, directory: bool = False) -> Iterator[Path]:
    """A fresh temporary file (or folder) beside ``path``; removed unless the caller renamed it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    prefix = f"{TEMP_MARK}{path.name}-"
    if directory:
        temporary = Path(tempfile.mkdtemp(prefix=prefix, dir=path.parent))
    else:
        handle, name = tempfile.mkstemp(prefix=prefix, suffix=path.suffix, dir=path.parent)
        os.close(handle)
        temporary = Path(name)
    # mkstemp/mkdtemp make owner-only entries; the renamed output gets what open() would give it.
    os.chmod(temporary, (0o777 if directory else 0o666) & ~_umask())
    try:
        yield temporary
    finally:
        if temporary.is_dir():
            shutil.rmtree(temporary, ignore_errors=True)
        elif temporary.exists():
            temporary.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync(path: Path) -> None:
    with open(path, "rb") as handle:
        os.fsync(handle.fileno())


@contextlib.contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """``with replacing(target) as tmp: write tmp`` -> ``tmp`` atomically becomes ``target``.

    For writers that want a file name (``np.savez``, ``cv2.imwrite``); the temporary keeps
    the target's suffix so such writers pick the right format. Nothing is replaced if the
    block raises.
    """
    path = Path(path)
    with temporary_sibling(path) as temporary:
        yield temporary
        _fsync(temporary)
        os.replace(temporary, path)


def write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns ``path``."""
    path = Path(path)
    with replacing(path) as temporary:
        temporary.write_bytes(data)
    return path


def write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically; returns ``path``."""
    return write_bytes(path, text.encode("utf-8"))


def write_json(path: str | Path, value: Any, **dumps: Any) -> Path:
    """``json.dumps(value, **dumps)`` plus a newline, written atomically."""
    return write_text(path, json.dumps(value, **dumps) + "\n")


def write_png(path: str | Path, image: Any) -> Path:
    """Encode a BGR/gray ``image`` as PNG (OpenCV) and write it atomically; folders are created."""
    import cv2  # lazy: the module is imported by code that never draws

    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"{path} must end in .png")
    ok, encoded = cv2.imencode(".png", image)
    if not ok:
        raise OSError(f"OpenCV could not encode the image for {path}")
    return write_bytes(path, encoded.tobytes())


def replace_dir(source: str | Path, target: str | Path) -> Path:
    """Swap the finished folder ``source`` in as ``target`` (a sibling of it).

    ``os.replace`` cannot rename over a non-empty folder, so an existing ``target`` is first
    renamed aside and removed after the swap; a kill between the two renames leaves the old
    folder under ``<target>.old`` (see :func:`recover_dir`), never a half-written ``target``.
    """
    source, target = Path(source), Path(target)
    old = target.with_name(target.name + ".old")
    if old.exists():
        shutil.rmtree(old)
    if target.exists():
        os.replace(target, old)
    os.replace(source, target)
    shutil.rmtree(old, ignore_errors=True)
    return target


def recover_dir(target: str | Path) -> Path:
    """Undo a :func:`replace_dir` killed between its renames: bring ``<target>.old`` back."""
    target = Path(target)
    old = target.with_name(target.name + ".old")
    if old.exists() and not target.exists():
        os.replace(old, target)
    return target

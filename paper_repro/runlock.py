"""One process per training run: an exclusive lock per run folder, for every trainer.

Two runs with the same name would interleave one ``progress.csv`` and overwrite each other's
checkpoints. ``with hold(run_folder): ...`` takes an ``flock`` on ``<runs>/.<name>.lock`` (beside
the run, so ``--fresh`` may delete the run folder itself) and refuses at once, naming the
holder, if another process has it. The kernel drops the lock when its process dies, so a
SIGKILLed run never leaves a stale lock behind. (No locking where ``fcntl`` does not exist.)
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
from pathlib import Path
from typing import Iterator

from paper_repro.validate import DataError

try:
    import fcntl
except ImportError:  # pragma: no cover - not POSIX
    fcntl = None


class RunLockedError(DataError):
    """Another process is training into the same run folder."""


def lock_path(run: str | Path) -> Path:
    run = Path(run)
    return run.parent / f".{run.name}.lock"


@contextlib.contextmanager
def hold(run: str | Path) -> Iterator[Path]:
    """Hold the run's lock for the block; :class:`RunLockedError` if another process holds it."""
    path = lock_path(run)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "a+") as handle:
        if fcntl is not None:
            try:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                handle.seek(0)
                holder = handle.read().strip() or "unknown"
                raise RunLockedError(f"{Path(run)}: another process is training this run ({holder}); wait for it "
                                     "to finish or use another run name") from None
        handle.seek(0)
        handle.truncate()
        handle.write(json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "since": time.strftime("%Y-%m-%d %H:%M:%S")}))
        handle.flush()
        try:
            yield path
        finally:
            handle.truncate(0)

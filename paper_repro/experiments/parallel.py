"""Parallel evaluation: run an episode function over episode specs in worker processes.

One job: ``run_episodes(episode, specs, setup=..., workers=N)`` returns ``[episode(state, spec)
for spec in specs]``, in spec order, where ``state = setup(*setup_args)`` is built once per
worker (the env, the policy) and reused for every episode that worker runs. ``workers=1`` runs
in this process, through the same two functions, so a serial run and a parallel one compute the
same thing. A tqdm bar counts the episodes as they finish. The worker processes are kept for the
next evaluation of the same process (``make reproduce`` runs a dozen), so the imports are paid once.

Same records for any number of workers: an episode must be a function of its spec alone. Every
evaluation in the kit resets its env with the spec's seed (gymnasium's ``np_random``, composer's
``random_state``, the physics) and acts deterministically; on top of that, the global ``random``,
``numpy.random`` and (when imported) ``torch`` generators are reseeded from ``spec.seed`` before
each episode, so nothing an episode draws depends on the worker that ran it or on which
episodes that worker ran before.

Start method: **spawn**. A forked child inherits the parent's threads' locks and device state
half-copied: a forked JAX (XLA's thread pools) may deadlock, and a MuJoCo EGL context does not
survive ``fork``. ``forkserver`` would avoid that too, but it forks its children from a server
that imports only what ``set_forkserver_preload`` names, so it saves little here, and it does not
exist on Windows; spawn works on every platform and every worker starts as a clean interpreter.
The cost is one import of the kit (jax, MuJoCo, torch: about 7 s per worker on the loaded 2-core
machine) per process and one ``setup`` per worker and evaluation (policy, env, JIT: about 4 s).
An evaluation of a handful of episodes (smoke scale) is therefore faster with ``workers=1``.

Functions passed as ``episode`` and ``setup`` must be module-level (spawn sends them by name), and
a script that starts workers needs the ``if __name__ == "__main__":`` guard spawn asks for.
A worker that raises fails the run with an :class:`EpisodeError` naming the episode and giving
the worker's traceback; a worker process that dies (killed, or a crash in native code) names the
episodes it may have been running. At most ``workers`` episodes are ever in flight, so an error
stops the run after those finish, and a crash can be pinned to at most that many episodes.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import random
import sys
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Mapping, Sequence

import numpy as np

START_METHOD = "spawn"


class EpisodeError(RuntimeError):
    """An episode failed in a worker (its traceback is in the message), or its worker died."""


def default_workers() -> int:
    """One worker per core this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # macOS, Windows
        return max(1, os.cpu_count() or 1)


MAX_WORKERS = 256  # processes; far more than any machine this kit runs on has cores


def check_workers(workers: int | None) -> int:
    """``workers`` as a positive integer (None: one per core); a clear error for anything else."""
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or not 1 <= workers <= MAX_WORKERS:
        raise ValueError(f"workers = {workers!r} is not allowed: use an integer in [1, {MAX_WORKERS}] (1 = serial, in "
                         "this process)")
    return int(workers)


def spec_seed(spec: Any) -> int:
    """The seed an episode spec carries (``spec.seed`` or ``spec["seed"]``)."""
    seed = spec.get("seed") if isinstance(spec, Mapping) else getattr(spec, "seed", None)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
        raise ValueError(f"episode spec {spec!r} has no integer 'seed': every episode needs its own seed")
    return int(seed)


def seed_globals(seed: int) -> None:
    """Reseed the process-wide generators, so an episode never sees another episode's draws."""
    random.seed(seed)
    np.random.seed(seed % 2**32)
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.manual_seed(seed)


def _describe(spec: Any, name: Callable[[Any], str] | None) -> str:
    return name(spec) if name is not None else repr(spec)


# ---------------------------------------------------------------- the worker side

_STATE_KEY: Any = None  # (setup, setup_args) of the state this worker holds
_STATE: Any = None


def _close_state() -> None:
    close = getattr(_STATE, "close", None)
    if callable(close):
        close()


def _state_for(setup: Callable[..., Any] | None, setup_args: tuple) -> Any:
    """This worker's state for one evaluation: built on its first episode, reused for the rest; the
    previous evaluation's state is closed when another evaluation's first episode arrives."""
    global _STATE, _STATE_KEY
    key = (setup, setup_args)
    if _STATE_KEY != key:
        _close_state()
        _STATE, _STATE_KEY = None, None
        _STATE = setup(*setup_args) if setup is not None else None
        _STATE_KEY = key
    return _STATE


def _run_one(setup: Callable[..., Any] | None, setup_args: tuple, episode: Callable[[Any, Any], Any],
             spec: Any) -> tuple[Any, str | None]:
    """(result, None), or (None, traceback) when the episode or the worker's setup raised."""
    try:
        state = _state_for(setup, setup_args)
    except BaseException:  # noqa: BLE001 - sent back to the parent, which names the episode
        return None, f"the worker's setup {getattr(setup, '__qualname__', setup)!s} failed:\n{traceback.format_exc()}"
    try:
        seed_globals(spec_seed(spec))
        return episode(state, spec), None
    except BaseException:  # noqa: BLE001
        return None, traceback.format_exc()


# ---------------------------------------------------------------- the pool, kept between evaluations

_POOL: ProcessPoolExecutor | None = None
_POOL_KEY: Any = None


def _pool(workers: int) -> ProcessPoolExecutor:
    """The worker processes, started once and kept for the next evaluation (``make reproduce`` runs
    a dozen: the kit's imports, seconds per worker, are paid once). A new pool is started when the
    number of workers or this process's environment (``PAPER_REPRO_*``, ``MUJOCO_GL``: what a
    worker reads at start) has changed since."""
    global _POOL, _POOL_KEY
    key = (workers, tuple(sorted(os.environ.items())), tuple(sys.path))
    if _POOL is None or _POOL_KEY != key:
        shutdown()
        _POOL = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(START_METHOD))
        _POOL_KEY = key
    return _POOL


def shutdown() -> None:
    """Stop the kept worker processes (also at exit)."""
    global _POOL, _POOL_KEY
    if _POOL is not None:
        _POOL.shutdown(wait=True, cancel_futures=True)
    _POOL, _POOL_KEY = None, None


atexit.register(shutdown)


# ---------------------------------------------------------------- the parent side

def run_episodes(episode: Callable[[Any, Any], Any], specs: Sequence[Any], setup: Callable[..., Any] | None = None,
                 setup_args: tuple = (), workers: int | None = 1, desc: str = "episodes",
                 name: Callable[[Any], str] | None = None, progress: bool = True,
                 on_result: Callable[[int, Any], None] | None = None) -> list[Any]:
    """``[episode(state, spec) for spec in specs]`` with ``state = setup(*setup_args)`` once per worker.

    ``workers``: processes (None: one per core; 1: serial, here). ``name(spec)`` labels an
    episode in errors; ``on_result(index, result)`` is called as each episode finishes (in
    completion order: checkpoints, progress), in this process.
    """
    from tqdm import tqdm

    specs = list(specs)
    workers = check_workers(workers)  # the pool's size; fewer specs than workers leave the rest idle
    for spec in specs:
        spec_seed(spec)  # every spec checked before any work
    results: list[Any] = [None] * len(specs)
    with tqdm(total=len(specs), desc=desc, unit="episode", disable=not progress, leave=False) as bar:
        if workers == 1 or not specs:
            _serial(episode, specs, setup, setup_args, name, results, bar, on_result)
        else:
            _parallel(episode, specs, setup, setup_args, workers, desc, name, results, bar, on_result)
    return results


def _serial(episode, specs, setup, setup_args, name, results, bar, on_result) -> None:
    state = setup(*setup_args) if setup is not None else None
    try:
        for index, spec in enumerate(specs):
            seed_globals(spec_seed(spec))
            try:
                results[index] = episode(state, spec)
            except Exception as error:
                raise EpisodeError(f"episode {_describe(spec, name)} failed: {error}") from error
            if on_result is not None:
                on_result(index, results[index])
            bar.update(1)
    finally:
        close = getattr(state, "close", None)
        if callable(close):
            close()


def _parallel(episode, specs, setup, setup_args, workers, desc, name, results, bar, on_result) -> None:
    pool = _pool(workers)
    queue = iter(enumerate(specs))
    in_flight: dict[Any, int] = {}

    def submit_next() -> None:
        for index, spec in queue:
            in_flight[pool.submit(_run_one, setup, tuple(setup_args), episode, spec)] = index
            return

    try:
        for _ in range(workers):  # at most one episode in flight per worker
            submit_next()
        while in_flight:
            done, _ = wait(in_flight, return_when=FIRST_COMPLETED)
            for future in done:
                index = in_flight.pop(future)
                try:
                    result, error = future.result()
                except BrokenProcessPool:
                    shutdown()
                    running = [index, *in_flight.values()]
                    labels = ", ".join(_describe(specs[i], name) for i in sorted(running))
                    raise EpisodeError(f"{desc}: a worker process died (killed, out of memory or a crash in native "
                                       f"code) while running episode {labels if len(running) == 1 else 'one of: ' + labels}"
                                       ) from None
                if error is not None:
                    raise EpisodeError(f"{desc}: episode {_describe(specs[index], name)} failed in a worker "
                                       f"process:\n{error}")
                results[index] = result
                if on_result is not None:
                    on_result(index, result)
                bar.update(1)
                submit_next()
    finally:
        for future in in_flight:  # an error or an interrupt: wait for nothing more than what is running
            future.cancel()
        wait(in_flight)

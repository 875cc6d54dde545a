"""``make sweep`` (``python -m paper_repro sweep``): N training seeds of the LL and the HL pipeline on Ray.

Every number in the README comes from one training run; this runs the pipeline that ships for
seeds 1..N (LL: SAC+HER; HL: expert demos recorded with that seed, then RLPD with that seed),
evaluates each with the paper's protocols (``sweep_trials``) and then writes the tables over
seeds and the claim table (``sweep_report``).

Ray: one task per trial, one CPU each. By default a local Ray instance on this machine with one
CPU per core (``ray.init(num_cpus=...)``, ``--cpus`` to change it); with ``RAY_ADDRESS`` set, the
existing cluster at that address (its nodes need this kit installed, the same checkout; run
folders stay on the node that trained them, so resuming a trial on another node needs a shared
``PAPER_REPRO_ROOT``). Results travel back to the driver, which validates and writes them.

Resuming. A trial is finished when its result file ``data/results/sweep/<kind>_seed<k>.json``
exists and validates (``results.SCHEMAS``); finished trials are skipped, the others are started
again and their trainers continue from the checkpoints in ``data/runs/sweep/<kind>_seed<k>/``.
Results are written as each trial ends, so a sweep killed half-way keeps what it finished.
Every start, skip, finish and failure is a line in ``data/runs/sweep/trials.jsonl``. At the end each
finished trial's policy is shipped to ``data/checkpoints/sweep/`` (``sweep_ship``), to be committed.

The encoder trunk is shared across HL seeds: every seed's run copies the one pretrained trunk
(``data/checkpoints/hl_rlpd/encoder.npz``) and freezes it, and only demos and RLPD vary with the
seed. Why: the claims are about the HL policy that RLPD learns on a fixed trunk, and pretraining
is a separate, self-supervised step of ~13-20 min per trunk on this machine. Shipping per-seed
trunks would also not fit the 60 MB budget: the trunk is 19.7 MB (float16), so three HL seeds'
trunks are 59 MB before the shipped policy's own (79 MB with it), five are 99 MB; per-seed policy
files are 80 kB each. The trunk's variance across pretraining seeds is therefore not measured.
"""

from __future__ import annotations

import json
import os
import time
from typing import Any, Sequence

from paper_repro import atomic, paths
from paper_repro.config import ConfigError
from paper_repro.experiments import results, sweep_trials
from paper_repro.experiments.sweep_trials import KINDS
from paper_repro.validate import DataError

# What a worker needs to see the same kit as the driver (scale, output root, rendering, code).
FORWARDED_ENV = ("PAPER_REPRO_SCALE", "PAPER_REPRO_ROOT", "PAPER_REPRO_CHECK_FINITE", "MUJOCO_GL", "PYTHONPATH")


def check_request(n: int, kinds: Sequence[str]) -> tuple[str, ...]:
    """The kinds to run; a bad N or an unknown kind is a ConfigError naming it, before any work."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError(f"sweep: n = {n!r} seeds is not allowed: need a whole number >= 1")
    kinds = tuple(kinds) or KINDS
    unknown = [k for k in kinds if k not in KINDS]
    if unknown:
        raise ConfigError(f"sweep: unknown trial kind {unknown[0]!r}; known: {', '.join(KINDS)}")
    return tuple(dict.fromkeys(kinds))


def result_name(kind: str, seed: int) -> str:
    """The trial's results file below ``data/results``."""
    return results.sweep_trial(kind, seed)


def finished(kind: str, seed: int) -> bool:
    """Whether the trial's result file exists and validates (a damaged one is rerun)."""
    path = paths.results_dir() / result_name(kind, seed)
    if not path.is_file():
        return False
    try:
        results.read_at(result_name(kind, seed), path)
    except (DataError, ValueError):
        return False
    return True


def log_path():
    return paths.run_dir("sweep") / "trials.jsonl"


def log(event: str, trial: str, **fields: Any) -> None:
    """One line of the trial log (appended whole: driver and workers may write at once)."""
    line = json.dumps({"time": round(time.time(), 3), "event": event, "trial": trial, **fields}) + "\n"
    with open(log_path(), "a") as handle:
        handle.write(line)


def read_log() -> list[dict[str, Any]]:
    path = log_path()
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] if path.exists() else []


def _trial_task(kind: str, seed: int, kill_at_step: int | None) -> dict[str, Any]:
    """What a Ray worker runs: one trial, logged."""
    name = sweep_trials.trial_name(kind, seed)
    log("start", name, pid=os.getpid())
    return sweep_trials.run(kind, seed, kill_at_step)


def _connect(cpus: int | None) -> bool:
    """Connect to ``RAY_ADDRESS`` or start a local instance; True when this call started it."""
    import ray

    if ray.is_initialized():
        return False
    address = os.environ.get("RAY_ADDRESS")
    if address:
        ray.init(address=address, log_to_driver=True)
    else:
        ray.init(num_cpus=cpus or os.cpu_count() or 1, include_dashboard=False, log_to_driver=True)
    return True


def run_trials(trials: Sequence[tuple[str, int]], *, cpus: int | None = None,
               kill_at_step: dict[str, int] | None = None) -> dict[str, str]:
    """Run the unfinished ``(kind, seed)`` trials on Ray; write each result as it arrives.

    Returns {trial: "skipped" | "finished" | "failed: <why>"}. ``kill_at_step`` ({trial name: env
    step}, LL only): that trial's worker kills itself there (tests of resuming).
    """
    outcome: dict[str, str] = {}
    pending = []
    for kind, seed in trials:
        name = sweep_trials.trial_name(kind, seed)
        if finished(kind, seed):
            outcome[name] = "skipped"
            log("skip", name, reason="result file exists and validates")
        else:
            pending.append((kind, seed))
    if not pending:
        return outcome
    kills = kill_at_step or {}
    jobs = {name: ((kind, seed, kills.get(name)), result_name(kind, seed))
            for kind, seed in pending for name in [sweep_trials.trial_name(kind, seed)]}
    return {**outcome, **_on_ray(_trial_task, jobs, cpus, done="finished", event="finish")}


def _on_ray(function: Any, jobs: dict[str, tuple[tuple, str]], cpus: int | None, done: str,
            event: str) -> dict[str, str]:
    """``function(*args)`` for every job {trial name: (args, results name)}, one Ray task of one CPU
    each; each returned result is validated and written as it arrives. {trial name: ``done`` or
    "failed: <why>"}; ``event`` names the log line of a success."""
    import ray

    outcome: dict[str, str] = {}
    started = _connect(cpus)
    try:
        env = {k: os.environ[k] for k in FORWARDED_ENV if k in os.environ}
        task = ray.remote(num_cpus=1, max_retries=0)(function).options(runtime_env={"env_vars": env})
        refs = {task.remote(*args): (name, out) for name, (args, out) in jobs.items()}
        waiting = list(refs)
        while waiting:
            ready, waiting = ray.wait(waiting, num_returns=1)
            name, out = refs[ready[0]]
            try:
                results.write(out, ray.get(ready[0]), indent=2, default=str)
            except (ray.exceptions.RayError, DataError, ValueError) as error:
                reason = f"{type(error).__name__}: {str(error).strip().splitlines()[0] if str(error).strip() else ''}"
                outcome[name] = f"failed: {reason}"
                log("fail", name, reason=reason)
            else:
                outcome[name] = done
                log(event, name)
    finally:
        if started:
            ray.shutdown()
    return outcome


def _refresh_task(seed: int, result: dict[str, Any], policy_dir: str) -> dict[str, Any]:
    """What a Ray worker runs to measure a finished HL trial's trajectory runs again, logged."""
    log("refresh", sweep_trials.trial_name("hl", seed), pid=os.getpid())
    return sweep_trials.refresh_trajectory(result, paths.root() / policy_dir)


def refresh_trajectories(seeds: Sequence[int], *, cpus: int | None = None) -> dict[str, str]:
    """Measure again, on Ray, the learned trajectory runs of the finished HL trials whose runs ended by
    another rule (``sweep_trials.trajectory_end``), on the policy each evaluated (its shipped copy in
    ``checkpoints/sweep/``); their training and success results are kept. Why: a change of where a
    run ends changes every length, and retraining to re-measure would cost an HL training per seed."""
    from paper_repro.experiments import sweep_ship

    outcome: dict[str, str] = {}
    jobs: dict[str, tuple[tuple, str]] = {}
    for seed in seeds:
        name = sweep_trials.trial_name("hl", seed)
        if not finished("hl", seed):
            outcome[name] = "not finished: run the sweep first"
            continue
        result = json.loads((paths.results_dir() / result_name("hl", seed)).read_text())
        if result["hl"].get("trajectory_end") == sweep_trials.trajectory_end():
            outcome[name] = "skipped"
            continue
        shipped = sweep_ship.shipped_dir("hl", seed)
        if not (shipped / "manifest.json").is_file():
            outcome[name] = f"failed: no shipped policy in {paths.portable(shipped)}"
            continue
        jobs[name] = ((seed, result, paths.portable(shipped)), result_name("hl", seed))
    if not jobs:
        return outcome
    return {**outcome, **_on_ray(_refresh_task, jobs, cpus, done="refreshed", event="refreshed")}


KINDS_LONGEST_FIRST = ("hl", "ll")  # an HL trial (demos, RLPD, three success tables) is ~3x an LL trial


def plan(n: int, kinds: Sequence[str], hl_n: int | None = None) -> list[tuple[str, int]]:
    """The ``(kind, seed)`` trials, longest first (HL before LL), so that the last trials to start are
    the short ones and no core idles at the end behind one long trial."""
    kinds = check_request(n, kinds)
    if hl_n is not None:
        check_request(hl_n, ("hl",))
    counts = {kind: (hl_n if kind == "hl" and hl_n is not None else n) for kind in kinds}
    return [(kind, seed) for kind in sorted(kinds, key=KINDS_LONGEST_FIRST.index) for seed in range(1, counts[kind] + 1)]



def ship_finished(trials: Sequence[tuple[str, int]]) -> None:
    """Copy each finished trial's evaluated policy into ``checkpoints/sweep/`` (``sweep_ship``), once;
    a trial whose run folder is not on this machine is named and left out."""
    from paper_repro.experiments import sweep_ship

    for kind, seed in trials:
        if not finished(kind, seed) or (sweep_ship.shipped_dir(kind, seed) / "manifest.json").exists():
            continue
        result = json.loads((paths.results_dir() / result_name(kind, seed)).read_text())
        try:
            print(f"  shipped {sweep_ship.ship(kind, seed, result)}")
        except (FileNotFoundError, DataError) as error:
            print(f"  not shipped: {error}")


def main(n: int = 5, kinds: Sequence[str] = (), cpus: int | None = None, report: bool = True,
         hl_n: int | None = None, refresh_trajectory: bool = False) -> dict[str, str]:
    """``sweep``: seeds 1..n of each kind (default: ll and hl; ``hl_n`` seeds of hl when given),
    resuming; then ``sweep-report``. ``refresh_trajectory``: only measure the finished HL trials'
    trajectory runs again where they ended by another rule (``refresh_trajectories``)."""
    trials = plan(n, kinds, hl_n)
    if cpus is not None and (isinstance(cpus, bool) or not isinstance(cpus, int) or cpus < 1):
        raise ConfigError(f"sweep: cpus = {cpus!r} is not allowed: need a whole number >= 1")
    started = time.perf_counter()
    if refresh_trajectory:
        outcome = refresh_trajectories([seed for kind, seed in trials if kind == "hl"], cpus=cpus)
        for name, what in outcome.items():
            print(f"  {name:12s} {what}")
        if report:
            from paper_repro.experiments import sweep_report

            sweep_report.main()
        return outcome
    outcome = run_trials(trials, cpus=cpus)
    seconds = time.perf_counter() - started
    for name, what in outcome.items():
        print(f"  {name:12s} {what}")
    ship_finished(trials)
    print(f"sweep: {len(trials)} trials in {seconds:.0f} s; results in {paths.results_dir() / 'sweep'}, "
          f"runs in {paths.runs_dir() / 'sweep'}")
    atomic.write_json(paths.run_dir("sweep") / "last_sweep.json",
                      {"n": n, "hl_n": hl_n, "trials": [sweep_trials.trial_name(*t) for t in trials], "seconds": round(seconds, 1), "outcome": outcome}, indent=2)
    if report:
        from paper_repro.experiments import sweep_report

        sweep_report.main()
    failed = [name for name, what in outcome.items() if what.startswith("failed")]
    if failed:
        raise SystemExit(f"sweep: {len(failed)} trial(s) failed ({', '.join(failed)}); rerun the same command to "
                         "resume them from their checkpoints")
    return outcome

"""HL training with expert interventions (``interventions.Intervener``): ``train.train``'s run, one loop changed.

The run folder, checkpoints, resume, evaluations and shipping are ``train.py``'s, called through its
steps (``_start``, ``_evaluate_and_save``, ...) rather than changed: ``train.py`` is in the import
closure of ``table-colours``' records, so an edit there would throw away every record made with it.
What differs is the episode (``_episode``), every env step:

* the stochastic policy proposes an action; the intervener flies it, or the expert's instead;
* the online buffer stores what was flown, so the critic learns from the expert's actions too;
* a refused proposal is also stored, ending the episode with the collision penalty
  (``InterventionRule.penalty``; ``interventions.refused_reward``), so the actor learns why;
* with ``InterventionRule.into_demos``, the expert's flown transitions also join the demos' half of
  every update batch (:func:`mixed_batch`), as HIL-SERL adds its interventions to the demo buffer.
  They stay rows of the online buffer; ``expert_rows.csv`` lists which (one row per expert step, its
  env step and buffer row), so a resume finds them in the checkpoint's buffer.

Evaluations fly the policy alone (``train._evaluate`` on the plain env). Sequential mode only.
``interventions.csv`` in the run folder has one row per training episode (rows past the checkpoint
are dropped on resume, as ``progress.csv``'s are).
"""

from __future__ import annotations

import csv
import shutil
import time
from pathlib import Path
from typing import Any

import jax
import numpy as np

from paper_repro import atomic, paths, runlock
from paper_repro import config as config_lib
from paper_repro.agents.high_level import buffers, encoder, run_settings
from paper_repro.agents.high_level import evaluate as evaluation
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level import train as train_lib
from paper_repro.agents.high_level.acting import acting_batch, features_of
from paper_repro.agents.high_level.interventions import Intervener, InterventionRule, refused_reward
from paper_repro.config import ConfigError, ExpertConfig, HLTrainConfig

LOG_FILE = "interventions.csv"
RULE_FILE = "interventions.json"
EXPERT_ROWS_FILE = "expert_rows.csv"
LOG_FIELDS = ("episode", "env_steps", "steps", "interventions", "expert_steps", "success", "collision")
EXPERT_ROW_FIELDS = ("env_steps", "row")


def check_rule(folder: Path, rule: InterventionRule, fresh: bool) -> None:
    """Refuse to resume a run trained with another rule; record the rule in a new run."""
    run_settings.keep(folder / RULE_FILE, rule.settings(), "the intervention rule", fresh)


def check_capacity(config: HLTrainConfig, rule: InterventionRule) -> None:
    """With ``into_demos`` the expert's rows are online-buffer rows: the buffer must never overwrite one. A run
    writes at most two rows per env step (the flown one and a refused proposal)."""
    needed = 2 * config.total_env_steps
    if rule.into_demos and config.buffer_capacity < needed:
        raise ConfigError(f"HLTrainConfig.buffer_capacity = {config.buffer_capacity}: with InterventionRule.into_demos "
                          f"the online buffer must hold every row of the run, at least 2 x total_env_steps = {needed}")


def read_log(path: str | Path) -> list[dict[str, int]]:
    """``interventions.csv``'s rows as numbers (an empty list when there is none); also reads ``expert_rows.csv``."""
    path = Path(path)
    if not path.exists():
        return []
    with open(path, newline="") as handle:
        return [{k: int(float(v)) for k, v in row.items()} for row in csv.DictReader(handle)]


def _write_log(path: Path, rows: list[dict], fields: tuple[str, ...] = LOG_FIELDS) -> None:
    with atomic.replacing(path) as temporary, open(temporary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)


def _expert_rows(folder: Path, online: buffers.FeatureBuffer, env_steps: int) -> list[dict[str, int]]:
    """The expert's rows up to the checkpoint at ``env_steps`` (later ones come again), each checked to be in
    the checkpoint's buffer."""
    rows = [row for row in read_log(folder / EXPERT_ROWS_FILE) if row["env_steps"] <= env_steps]
    beyond = [row["row"] for row in rows if row["row"] >= len(online)]
    if beyond:
        raise buffers.BufferError(f"{folder / EXPERT_ROWS_FILE} lists rows {beyond[:3]} of an online buffer of "
                                  f"{len(online)} rows at env step {env_steps}: start over with --fresh")
    return rows


def _place(mask: np.ndarray, first: Any, second: Any) -> Any:
    """Rows of ``first`` where ``mask`` holds and of ``second`` elsewhere, in order (batches of the same structure)."""
    if isinstance(first, dict):
        return {key: _place(mask, first[key], second[key]) for key in first}
    out = np.empty((len(mask),) + first.shape[1:], first.dtype)
    out[mask], out[~mask] = first, second
    return out


def mixed_batch(demos: buffers.FeatureBuffer, online: buffers.FeatureBuffer, expert_rows: np.ndarray,
                rng: np.random.Generator, rows: int) -> dict:
    """``buffers.symmetric_batch`` with the online buffer's ``expert_rows`` added to the demos' half: its rows are
    drawn uniformly from the demos and those rows together (HIL-SERL's demo buffer), the other half from the
    whole online buffer. Without expert rows it is ``symmetric_batch``, draw for draw."""
    if len(expert_rows) == 0:
        return buffers.symmetric_batch(demos, online, rng, rows)
    if rows % 2:
        raise buffers.BufferError(f"mixed_batch: rows = {rows} must be even (half demos, half online)")
    picks = rng.integers(0, len(demos) + len(expert_rows), size=rows // 2)
    from_demos = picks < len(demos)
    demo_half = _place(from_demos, demos.gather(picks[from_demos], rng),
                       online.gather(expert_rows[picks[~from_demos] - len(demos)], rng))
    return buffers.interleave(demo_half, online.sample(rng, rows // 2))


def train(config: HLTrainConfig, rule: InterventionRule = InterventionRule(), expert: ExpertConfig = ExpertConfig(),
          *, demo_path: str | Path | None = None, trunk_path: str | Path | None = None, fresh: bool = False,
          env=None, allow_random_trunk: bool = False, progress: bool = True) -> dict[str, Any]:
    """Train (or resume) with interventions; the run summary with the interventions' totals.
    ``expert`` is the intervening expert's config (the demos'); ``env`` replaces the HL env (tests)."""
    if config.mode != "sequential":
        raise ConfigError(f"HLTrainConfig.mode = {config.mode!r}: training with interventions runs the sequential "
                          "loop only (mode='sequential')")
    if not isinstance(rule, InterventionRule):
        raise TypeError(f"rule = {rule!r} is not allowed: pass an InterventionRule")
    check_capacity(config, rule)
    train_lib._check_mode(config, env)
    folder = paths.run_dir(config.run_name, make=False)
    if fresh or not (folder / "config.json").exists():
        train_lib._check_sources(None, None if allow_random_trunk else trunk_path, demo_path)
    with runlock.hold(paths.run_dir(config.run_name)):
        return _train(config, rule, expert, demo_path, trunk_path, fresh, env, allow_random_trunk, progress)


def _train(config, rule, expert, demo_path, trunk_path, fresh, env, allow_random_trunk, progress) -> dict[str, Any]:
    """``train.train._train``'s steps in its order, with this module's episode."""
    folder = paths.run_dir(config.run_name)
    if fresh:
        shutil.rmtree(folder)
        folder = paths.run_dir(config.run_name)
    train_lib._check_run(folder, config)
    check_rule(folder, rule, False)
    started = time.perf_counter()
    started_run = (folder / "config.json").exists()
    trunk = train_lib._trunk(folder, config, None, allow_random_trunk, started_run, trunk_path)
    extractor = encoder.FeatureExtractor(config.agent.trunk, trunk.params, views=config.agent.augment_views,
                                         pad=config.agent.drq_pad, seed=config.seed)
    demos, demo_info = train_lib._demos(folder, config, extractor, demo_path, started_run, progress)
    if not (folder / "config.json").exists():
        train_lib._write_json(folder / "config.json", {"config": train_lib._json(config_lib.describe(config)),
                                                       "config_hash": train_lib.run_hash(config), "trunk": trunk.info,
                                                       "demos": demo_info, "interventions": rule.settings()})
    own_env = env is None
    env = evaluation.make_env(controller=config.controller, env_config=config.env) if own_env else env
    run = train_lib._start(config, folder, trunk, extractor, demos, demo_info, env, started, progress)
    log = [row for row in read_log(folder / LOG_FILE) if row["env_steps"] <= run.counters.env_steps]
    expert_rows = _expert_rows(folder, run.online, run.counters.env_steps) if rule.into_demos else None
    intervener = Intervener(rule, expert)
    reason = train_lib._stop_reason(run)
    try:
        while reason is None:
            log.append(_episode(run, intervener, rule, expert_rows))
            _write_log(folder / LOG_FILE, log)
            if expert_rows is not None:  # before the checkpoint that holds them
                _write_log(folder / EXPERT_ROWS_FILE, expert_rows, EXPERT_ROW_FIELDS)
            reason = train_lib._evaluate_and_save(run)
    finally:
        run.bar.close()
        if own_env:
            env.close()
    summary = train_lib._finish(run, reason, shipped=False)
    totals = {"interventions": sum(r["interventions"] for r in log), "expert_steps": sum(r["expert_steps"] for r in log),
              "episodes_with_interventions": sum(r["interventions"] > 0 for r in log)}
    if expert_rows is not None:
        totals["expert_rows_in_demo_half"] = len(expert_rows)
    summary = {**summary, **totals, "intervention_rule": rule.settings()}
    train_lib._write_json(folder / "summary.json", summary)
    return summary


def _episode(run: train_lib.Run, intervener: Intervener, rule: InterventionRule,
             expert_rows: list[dict[str, int]] | None = None) -> dict[str, int]:
    """One training episode with interventions (``train._episode`` otherwise): its log row. ``expert_rows``
    (``into_demos``) gets the expert's online rows, and the demos' half of each batch draws from them."""
    config, counters, env = run.config, run.counters, run.env
    low, high = env.action_space.low, env.action_space.high
    batch_rows = config.agent.utd * config.agent.batch_size
    obs, info = env.reset(seed=int(config.seed * 1_000_003 + counters.episodes))
    intervener.reset(env.unwrapped.scenario)
    features = features_of(run.extractor, obs)
    episode_return, done, steps = 0.0, False, 0
    # the rows as the batch draws them, grown as the expert flies (not rebuilt every update)
    expert_index = None if expert_rows is None else np.array([r["row"] for r in expert_rows], np.int64)
    while not done:
        key = jax.random.fold_in(run.act_key, counters.env_steps)
        proposed = np.asarray(run.agent.sample_actions(acting_batch(features), key))[0]
        flown, by_expert, started = intervener.act(policy_lib.to_env_action(proposed, low, high), info)
        if started and rule.penalty:  # the refused proposal, as if flown into the obstacle
            run.online.add(features, proposed, refused_reward(info, env.unwrapped.config), True, features)
        action = policy_lib.to_normalised(flown, low, high) if by_expert else proposed
        obs, reward, terminated, truncated, info = env.step(flown)
        next_features = features_of(run.extractor, obs)
        run.online.add(features, action, reward, terminated, next_features)
        features = next_features
        episode_return += reward
        done = terminated or truncated
        counters.env_steps += 1
        steps += 1
        if by_expert and expert_rows is not None:
            expert_rows.append({"env_steps": counters.env_steps, "row": len(run.online) - 1})
            expert_index = np.append(expert_index, len(run.online) - 1)
        if len(run.online) >= config.learning_starts:
            batch = (buffers.symmetric_batch(run.demos, run.online, run.rng, batch_rows) if expert_rows is None else
                     mixed_batch(run.demos, run.online, expert_index, run.rng, batch_rows))
            run.agent, update_info = run.agent.update(batch)
            counters.updates += 1
            if counters.updates % 50 == 1 or done:
                run.last_info = {k: float(v) for k, v in update_info.items()}
        run.bar.update(1)
    counters.episodes += 1
    counters.recent_returns = (counters.recent_returns + [episode_return])[-20:]
    counters.recent_successes = (counters.recent_successes + [bool(info["is_success"])])[-20:]
    run.bar.set_postfix(updates=counters.updates, ep_return=f"{episode_return:.1f}",
                        expert=f"{intervener.expert_steps}/{steps}")
    return {"episode": counters.episodes, "env_steps": counters.env_steps, "steps": steps,
            "interventions": intervener.interventions, "expert_steps": intervener.expert_steps,
            "success": int(bool(info["is_success"])), "collision": int(bool(info["collision"]))}

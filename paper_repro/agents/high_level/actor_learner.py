"""SERL's actor/learner split of HL training (``HLTrainConfig.mode = "actor_learner"``): an actor
process steps the env while the trainer's process updates, so the two costs overlap on two cores.

Processes, not threads, because threads did not overlap here. Measured on this 2-core machine
(``mode_bench.concurrency``: cpu preset, batch 256, utd 4, the HL env with both trunks in the
loop and the learned LL controller; 30 s windows, load average 9-11 from a background sweep, so
the ratios matter, not the figures): the actor alone 22.4 env steps/s, the learner alone 12.2 updates/s, the two taking
turns (the sequential trainer) 8.0 steps/s with as many updates; an actor thread beside a
learner thread 5.3 steps/s and 3.9 updates/s, worse than taking turns (JAX releases the GIL only
while a compiled call runs, the env's Python between MuJoCo calls holds it, and both threads
share one XLA thread pool); an actor process beside the learner 20.7 steps/s and 9.8 updates/s.
Again at load 17 (20 s windows): alone 15.8 and 10.0, taking turns 5.9, threads 5.9 + 5.6,
processes 7.7 + 8.6: with seven other busy processes on the two cores the gain shrinks.
What a process costs: its own start (imports, env, compiling the trunk: seconds) and pickling
each transition's features into a queue (small beside an env step).

SERL's design (rail-berkeley/serl ``async_drq_sim.py``, agentlace): the actor acts with the
policy parameters it last received and streams transitions to the learner's replay buffer; the
learner waits until the buffer holds ``training_starts`` rows, then updates and publishes its
parameters every ``steps_per_update`` updates. Here, the same with these choices:

* The UTD bound. The learner does update number ``u`` only once the actor's env step
  ``learning_starts + u - 1`` has arrived, so it never does more than one ``update``
  (``agent.utd`` critic steps) per env step, exactly the sequential trainer's count at each env
  step; while it is at the bound it waits on the transition queue (SERL's learner waits for the
  buffer only at the start and then runs free).
* The other way round, the actor waits when the updates it knows of (the pushed policy's
  update count) are ``actor_lead_limit`` or more behind that bound (0: it never waits, as
  SERL's actor), so a slow learner cannot leave the run with far fewer updates per env step
  than the sequential recipe that chose the budget. The learner pushes before it waits, so the
  two never wait on each other.
* Evaluations run in the actor at the sequential trainer's episode ends, with the policy it
  holds (at most ``param_push_interval`` updates old), while the learner goes on; the evaluated
  parameters come back with the records, so the checkpoint's best policy is exactly the one
  evaluated. The learner owns the run: buffers, counters, progress rows and checkpoints.
* Checkpoints, resume, kills: the learner checkpoints when an episode-end message arrives, at
  which point its buffer holds exactly the transitions up to that episode end (one FIFO queue);
  the checkpoint has the format of a sequential run's, the actor's augmentation rng included,
  and a resumed actor starts a fresh episode, as in the sequential trainer. The actor ignores
  SIGINT and exits when its parent is gone (``os.getppid`` changes), so a SIGKILLed learner
  leaves no actor stepping on.

Determinism: not bit-reproducible. Which policy the actor holds at a given env step depends on
how fast each process ran, so runs differ from one another and from the sequential mode. What
can be seeded is: episode resets (``seed``, episode count), acting keys (folded with the env
step), augmentation views (the extractor's rng, carried across resumes), batch sampling (the
learner's rng), the agent's initialisation and evaluation goals (``eval_seed``).
"""

from __future__ import annotations

import dataclasses
import multiprocessing
import os
import queue
import signal
import traceback
from typing import Any

import jax
import jax.numpy as jnp
import numpy as np

from paper_repro.agents.high_level import acting, checkpoint, encoder
from paper_repro.agents.high_level import evaluate as evaluation
from paper_repro.agents.high_level import policy as policy_lib
from paper_repro.agents.high_level.rlpd import RLPDAgent
from paper_repro.config import HLTrainConfig

WAIT_S = 1.0  # how long one blocking wait lasts before checking the other process is alive


class ActorError(RuntimeError):
    """The actor process failed or vanished."""


def allowed_updates(config: HLTrainConfig, env_steps: int) -> int:
    """Updates the UTD bound allows after ``env_steps`` env steps: one per step from ``learning_starts``."""
    return max(0, env_steps - config.learning_starts + 1)


def policy_numpy(agent: RLPDAgent) -> dict:
    """The acting parameters as numpy arrays: what crosses to the actor."""
    return jax.device_get(checkpoint.policy_arrays(agent))


def with_policy(agent: RLPDAgent, policy: dict) -> RLPDAgent:
    """``agent`` acting with ``policy``'s parameters (encoder heads and actor); the rest unchanged."""
    critic = agent.critic.replace(params={**agent.critic.params, "encoder": policy["encoder"]})
    return agent.replace(critic=critic, actor=agent.actor.replace(params=policy["actor"]))


@dataclasses.dataclass(frozen=True)
class Evaluation:
    """An evaluation's episode records and the policy parameters evaluated."""

    records: list
    policy: dict


@dataclasses.dataclass(frozen=True)
class EpisodeEnd:
    """Sent after an episode's last transition: its outcome, the actor's rng, an evaluation if due."""

    episodes: int  # episodes finished so far, this one included
    env_steps: int
    episode_return: float
    success: bool
    extractor_rng: dict
    evaluation: Evaluation | None


@dataclasses.dataclass(frozen=True)
class ActorStart:
    """Everything the actor process starts from (a fresh run's or the last checkpoint's state)."""

    config: HLTrainConfig
    trunk_path: str
    extractor_rng: dict
    agent: RLPDAgent  # the learner's, as numpy arrays (building one here would compile its initialisation)
    updates: int  # the learner's update count at ``agent``
    env_steps: int
    episodes: int
    evaluations: int
    next_eval: int
    parent_pid: int


class ActorProcess:
    """The actor as a spawned process, with the learner's ends of its two queues.

    ``receive`` gives ``("step", features, action, reward, terminated, next_features)`` or
    ``("episode", EpisodeEnd)``; ``push`` sends the learner's policy; ``final_evaluation`` stops
    the actor after evaluating a policy. Leaving the ``with`` block stops it (terminates it if it
    does not stop).
    """

    def __init__(self, start: ActorStart):
        context = multiprocessing.get_context("spawn")  # fork would copy a JAX runtime's threads
        self.outbox, self.inbox = context.Queue(), context.Queue()  # actor -> learner, learner -> actor
        self.process = context.Process(target=run_actor, args=(start, self.outbox, self.inbox), name="hl-actor",
                                       daemon=True)
        self.stopped = False

    def __enter__(self) -> "ActorProcess":
        self.process.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        if not self.stopped:
            self.inbox.put(("stop", None))
        self.process.join(timeout=30)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join()
        self.outbox.cancel_join_thread()
        self.inbox.cancel_join_thread()

    def receive(self, wait: bool) -> tuple | None:
        """The actor's next message; None if there is none and ``wait`` is False."""
        while True:
            try:
                message = self.outbox.get(timeout=WAIT_S) if wait else self.outbox.get_nowait()
            except queue.Empty:
                if not self.process.is_alive():
                    raise ActorError(f"the HL actor process exited (code {self.process.exitcode}) without a "
                                     "message; its output above says why") from None
                if not wait:
                    return None
                continue
            if message[0] == "error":
                raise ActorError(f"the HL actor process failed:\n{message[1]}")
            return message

    def push(self, updates: int, agent: RLPDAgent) -> None:
        """Send the learner's current policy (after ``updates`` updates)."""
        self.inbox.put(("policy", updates, policy_numpy(agent)))

    def final_evaluation(self, agent: RLPDAgent) -> Evaluation:
        """Stop the actor after it evaluates ``agent``'s policy (transitions it sends meanwhile are dropped)."""
        self.inbox.put(("stop", policy_numpy(agent)))
        self.stopped = True
        while True:
            message = self.receive(wait=True)
            if message[0] == "evaluated":
                return message[1]


# ---------------------------------------------------------------------- the actor process


class _Stop(Exception):
    """The learner asked the actor to stop (``policy``: evaluate it first) or is gone."""

    def __init__(self, policy: dict | None):
        super().__init__("stop")
        self.policy = policy


class _Actor:
    """The actor's state in its process: env, extractor, the policy it acts with, its counters."""

    def __init__(self, start: ActorStart, outbox, inbox):
        config = start.config
        self.config, self.start, self.outbox, self.inbox = config, start, outbox, inbox
        trunk, _ = encoder.load_trunk(start.trunk_path, config.agent.trunk)
        self.extractor = encoder.FeatureExtractor(config.agent.trunk, trunk, views=config.agent.augment_views,
                                                  pad=config.agent.drq_pad, seed=config.seed)
        self.extractor.rng.bit_generator.state = start.extractor_rng
        self.env = evaluation.make_env(controller=config.controller, env_config=config.env)
        self.agent = jax.tree_util.tree_map(jnp.asarray, start.agent)
        self.policy, self.updates = policy_numpy(self.agent), start.updates
        self.env_steps, self.episodes = start.env_steps, start.episodes
        self.evaluations, self.next_eval = start.evaluations, start.next_eval
        self.act_key = jax.random.PRNGKey(config.seed + 7)  # the sequential trainer's acting key

    def behind(self) -> bool:
        """Whether the learner's known updates lag the UTD bound by ``actor_lead_limit`` or more."""
        limit = self.config.actor_lead_limit
        return bool(limit) and allowed_updates(self.config, self.env_steps) - self.updates >= limit

    def check_inbox(self, until_stop: bool = False) -> None:
        """Take the newest policy sent; wait for one while too far ahead (or, ``until_stop``, for the
        stop); raise _Stop on a stop or when the learner is gone."""
        while True:
            waiting = until_stop or self.behind()
            try:
                message = self.inbox.get(timeout=WAIT_S) if waiting else self.inbox.get_nowait()
            except queue.Empty:
                if os.getppid() != self.start.parent_pid:
                    raise _Stop(None) from None  # the learner died (SIGKILL): nobody to send to
                if waiting:
                    continue
                return
            if message[0] == "stop":
                raise _Stop(message[1])
            _, self.updates, self.policy = message
            self.agent = with_policy(self.agent, self.policy)

    def evaluate(self, policy: dict) -> Evaluation:
        """The sequential trainer's evaluation, of ``policy``, in this process's env."""
        config = self.config
        pol = policy_lib.HLPolicy(config.agent, self.extractor, policy,
                                  metadata={"subgoal_reference": config.env.subgoal_reference})
        record = acting.evaluation_recorder(self.env.scenario, self.evaluations) if config.record_eval else None
        records = evaluation.evaluate(pol, config.env.goal_areas, config.eval_episodes_per_area, config.eval_seed,
                                      env=self.env, env_config=config.env, record=record, progress=False)
        self.evaluations += 1
        return Evaluation(records, policy)

    def episode(self) -> None:
        """One training episode, each transition sent as it happens; then its end (and an evaluation if due)."""
        config, env = self.config, self.env
        low, high = env.action_space.low, env.action_space.high
        obs, info = env.reset(seed=int(config.seed * 1_000_003 + self.episodes))
        features = acting.features_of(self.extractor, obs)
        episode_return, done = 0.0, False
        while not done:
            self.check_inbox()
            key = jax.random.fold_in(self.act_key, self.env_steps)
            action = np.asarray(self.agent.sample_actions(acting.acting_batch(features), key))[0]
            obs, reward, terminated, truncated, info = env.step(policy_lib.to_env_action(action, low, high))
            next_features = acting.features_of(self.extractor, obs)
            self.outbox.put(("step", features, action, float(reward), bool(terminated), next_features))
            features = next_features
            episode_return += reward
            done = terminated or truncated
            self.env_steps += 1
        self.episodes += 1
        result = None
        if self.env_steps >= self.next_eval:  # the sequential trainer's rule (train._evaluate_and_save)
            self.next_eval = (self.env_steps // config.eval_every + 1) * config.eval_every
            result = self.evaluate(self.policy)
        self.outbox.put(("episode", EpisodeEnd(self.episodes, self.env_steps, float(episode_return),
                                               bool(info["is_success"]), self.extractor.rng.bit_generator.state,
                                               result)))

    def run(self) -> None:
        """Episodes until the budget is spent, then wait for the learner's stop."""
        try:
            while self.env_steps < self.config.total_env_steps:
                self.episode()
            self.check_inbox(until_stop=True)  # nothing more to step: wait for the stop
        except _Stop as stop:
            if stop.policy is not None:
                self.outbox.put(("evaluated", self.evaluate(stop.policy)))
        finally:
            self.env.close()


def run_actor(start: ActorStart, outbox, inbox) -> None:
    """The actor process's entry point: errors go to the learner as text, Ctrl-C is the learner's."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    outbox.cancel_join_thread()  # never block exiting on a learner that is gone
    try:
        _Actor(start, outbox, inbox).run()
    except BaseException:  # noqa: BLE001 - everything the learner should hear about
        outbox.put(("error", traceback.format_exc()))
        raise

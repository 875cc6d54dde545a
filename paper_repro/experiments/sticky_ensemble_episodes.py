"""The episodes of ``table-sticky-ensembles``: one ensemble flown by the sticky medoid rule.

The episodes, the ensembles and their flight are ``seed_ensemble_episodes``' with one change, the policy
(``agents.high_level.sticky_ensemble``), so a record here and the medoid's there differ only by the rule.
Kept apart from the table for the reason ``seed_ensemble_episodes`` is: the records' code key hashes this
module's import closure, not the table's.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from paper_repro.experiments import parallel
from paper_repro.experiments import seed_ensemble_episodes as see
from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg

STEM = "sticky_ensemble_episodes"
RULE = "sticky medoid"  # agents/high_level/sticky_ensemble.py's


class Worker:
    """One worker's sticky ensemble and HL env on one set's scenes (built once, reused)."""

    def __init__(self, members: tuple[str, ...], scenario: str):
        from paper_repro.agents.high_level import evaluate, sticky_ensemble
        from paper_repro.config import HighLevelEnvConfig

        self.policy = sticky_ensemble.load_sticky(members)
        self.env = evaluate.make_env(env_config=self.policy.env_config(HighLevelEnvConfig(scenario=scenario)))

    def close(self) -> None:
        self.env.close()


def run_one(worker: Worker, spec: tg.Episode) -> dict[str, Any]:
    """One episode, recorded as the medoid's are, with the times the followed member changed."""
    return {**see.run_one(worker, spec), "switches": worker.policy.switches}


def evaluate(ensemble: see.Ensemble, specs: Mapping[str, Sequence[tg.Episode]], workers: int | None,
             store: tg.Checkpoint) -> list[dict]:
    """``ensemble`` on every set's episodes, each set in its own scene; finished episodes from ``store``
    are reused and each new one is saved to it as it ends."""
    key = see.ensemble_key(ensemble, RULE)
    done = store.done(key)
    members = tuple(str(folder) for folder in ensemble.folders)
    for name, chosen in specs.items():
        todo = [spec for spec in chosen if tg.episode_key(spec) not in done]

        def keep(index: int, record: dict, todo=todo) -> None:
            store.add(key, tg.episode_key(todo[index]), record)

        if todo:
            parallel.run_episodes(run_one, todo, Worker, (members, tc.scenario_of(name)), workers=workers,
                                  desc=f"{STEM} {ensemble.name}: {name}", on_result=keep,
                                  name=lambda s: f"{s.set} {s.goal_area} #{s.index} (seed {s.seed})")
    return [done[tg.episode_key(spec)] for chosen in specs.values() for spec in chosen]


def measure(found: Sequence[see.Ensemble], per_area: int, layouts: int, workers: int | None, checkpoint: Path,
            fresh: bool = False, committed: Mapping[str, Any] | None = None) -> tuple[dict, str, dict[str, list[dict]]]:
    """Every ensemble of ``found`` on ``seed_ensemble_episodes``' episodes, reusing finished ones (``checkpoint``,
    ``committed``): (protocol, the records' fingerprint, {ensemble name: records})."""
    specs = see.episodes(per_area, layouts)
    protocol = {**tg.protocol_of(per_area, layouts), "sets": list(specs), "rule": RULE}
    store = tg.Checkpoint(protocol, path=checkpoint, fresh=fresh, code=tg.code_key(STEM), committed=committed)
    return protocol, store.fingerprint, {e.name: evaluate(e, specs, workers, store) for e in found}

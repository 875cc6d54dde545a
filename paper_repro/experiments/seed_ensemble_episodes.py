"""The episodes of ``table-seed-ensembles``: which seeds form each ensemble, and one ensemble's flight.

Kept apart from the table, which draws rows and notes from these records: the records' code key
(``table_generalisation.code_key``) hashes this module's import closure, the code that decides an
episode, so an edit to how the table reads does not throw the episodes away.
"""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path
from typing import Any, Mapping, Sequence

from paper_repro.experiments import parallel
from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg

STEM = "seed_ensemble_episodes"
ENSEMBLE_SIZE = 3  # members per ensemble: the smallest with a majority
RULE = "medoid"  # seed_ensemble's rule


@dataclasses.dataclass(frozen=True)
class Ensemble:
    """Seeds of one table-colours policy flown together."""

    variant: str  # table-colours' row name of the pipeline (its seed 0)
    seeds: tuple[int, ...]
    folders: tuple[Path, ...]

    @property
    def name(self) -> str:
        return f"{self.variant}, seeds {', '.join(str(s) for s in self.seeds)}"

    def member_names(self) -> list[str]:
        """The members' row names in table-colours (seed 0: the variant's own)."""
        return [self.variant if s == 0 else tg.seed_label(self.variant, s) for s in self.seeds]


def seed_folders(flags: Mapping[str, bool]) -> dict[int, Path]:
    """{RLPD seed: folder} of one pipeline's trained seeds, in seed order."""
    from paper_repro.experiments import randomised_hl

    first = randomised_hl.shipped_dir(0, **flags)
    found = {0: first} if (first / "policy.npz").exists() else {}
    return dict(sorted({**found, **randomised_hl.other_seeds(0, **flags)}.items()))


def ensembles(size: int = ENSEMBLE_SIZE) -> list[Ensemble]:
    """Every table-colours pipeline's trained seeds in disjoint groups of ``size``, in seed order."""
    out = []
    for variant, flags in tc.POLICIES.items():
        found = list(seed_folders(flags).items())
        for start in range(0, len(found) - size + 1, size):
            group = found[start:start + size]
            out.append(Ensemble(variant, tuple(s for s, _ in group), tuple(f for _, f in group)))
    return out


class Worker:
    """One worker's seed ensemble and HL env on one set's scenes (built once, reused)."""

    def __init__(self, members: tuple[str, ...], rule: str, scenario: str):
        from paper_repro.agents.high_level import evaluate, seed_ensemble
        from paper_repro.config import HighLevelEnvConfig

        self.policy = seed_ensemble.load_ensemble(members, rule)
        self.env = evaluate.make_env(env_config=self.policy.env_config(HighLevelEnvConfig(scenario=scenario)))

    def close(self) -> None:
        self.env.close()


def run_one(worker: Worker, spec: tg.Episode) -> dict[str, Any]:
    """One episode, recorded as table-generalisation records it, with the HL steps each member's subgoal flew."""
    record = tg.run_one(worker, spec)
    return {**record, "flown": worker.policy.flown.tolist()}


def ensemble_key(ensemble: Ensemble, rule: str = RULE) -> str:
    """A short hash of the members' files and the rule, so records are reused only for the same ensemble."""
    keys = [tg.policy_key(folder) for folder in ensemble.folders]
    return hashlib.sha256(" ".join([rule, *keys]).encode()).hexdigest()[:16]


def episodes(per_area: int, layouts: int) -> dict[str, list[tg.Episode]]:
    """table-colours' episodes of sets (a)-(c) (its colour diagnostic left out)."""
    specs = tc.episodes(per_area, layouts)
    return {name: specs[name] for name in tc.SETS}


def evaluate(ensemble: Ensemble, specs: Mapping[str, Sequence[tg.Episode]], workers: int | None,
             store: tg.Checkpoint) -> list[dict]:
    """``ensemble`` on every set's episodes, each set in its own scene; finished episodes from ``store``
    are reused and each new one is saved to it as it ends."""
    key = ensemble_key(ensemble)
    done = store.done(key)
    members = tuple(str(folder) for folder in ensemble.folders)
    for name, chosen in specs.items():
        todo = [spec for spec in chosen if tg.episode_key(spec) not in done]

        def keep(index: int, record: dict, todo=todo) -> None:
            store.add(key, tg.episode_key(todo[index]), record)

        if todo:
            parallel.run_episodes(run_one, todo, Worker, (members, RULE, tc.scenario_of(name)), workers=workers,
                                  desc=f"{STEM} {ensemble.name}: {name}", on_result=keep,
                                  name=lambda s: f"{s.set} {s.goal_area} #{s.index} (seed {s.seed})")
    return [done[tg.episode_key(spec)] for chosen in specs.values() for spec in chosen]


def measure(found: Sequence[Ensemble], per_area: int, layouts: int, workers: int | None, checkpoint: Path,
            fresh: bool = False, committed: Mapping[str, Any] | None = None) -> tuple[dict, str, dict[str, list[dict]]]:
    """Every ensemble of ``found`` on the episodes, reusing finished ones (``checkpoint``, ``committed``):
    (protocol, the records' fingerprint, {ensemble name: records})."""
    specs = episodes(per_area, layouts)
    protocol = {**tg.protocol_of(per_area, layouts), "sets": list(specs), "rule": RULE, "size": ENSEMBLE_SIZE}
    store = tg.Checkpoint(protocol, path=checkpoint, fresh=fresh, code=tg.code_key(STEM), committed=committed)
    return protocol, store.fingerprint, {e.name: evaluate(e, specs, workers, store) for e in found}

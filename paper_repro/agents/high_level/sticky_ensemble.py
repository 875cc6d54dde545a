"""A seed ensemble that keeps flying one member while that member stays in the majority.

The medoid rule (``seed_ensemble``) votes afresh at every HL step, so over one episode the subgoal
passes from member to member: a committee of nine flies every member's subgoal on some steps, and each
member plans its own way round an obstacle. Stitching the steps of several plans can add a miss that
no member makes alone (``table-ensemble-sizes``: the committee of the 0.6 m intervention pipeline's
nine seeds misses the occluded area behind the lying cylinder, which each of the nine meets alone).
The sticky rule commits to a member instead:

* the first HL step flies the medoid's subgoal, as ``seed_ensemble`` does;
* each later step flies the member flown the step before, for as long as its proposal is no farther
  from the others' than the median member's (its summed distance at most the median): it is still
  among the central half of the committee;
* once it is not, the medoid of that step flies and becomes the member followed.

The rule has no threshold to tune: "central half" is the median of the members' own summed
distances, in ``seed_ensemble``'s normalised space with the yaw wrapped. A committee of one member
flies it on every step, as the medoid does.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from paper_repro.agents.high_level import seed_ensemble

RULE = "sticky medoid"


def summed_distances(proposals: np.ndarray) -> np.ndarray:
    """Each member's summed distance (K,) to the others' proposals."""
    return np.linalg.norm(seed_ensemble.differences(np.asarray(proposals, np.float64)), axis=-1).sum(axis=1)


def sticky_index(proposals: np.ndarray, last: int | None) -> int:
    """The member to fly: ``last`` while its summed distance is at most the median, else the medoid."""
    if last is not None:
        if not 0 <= last < len(proposals):
            raise ValueError(f"last member = {last} is not allowed; the committee has members 0..{len(proposals) - 1}")
        summed = summed_distances(proposals)
        if summed[last] <= np.median(summed) + 1e-12:
            return int(last)
    return seed_ensemble.medoid_index(proposals)


class StickyEnsemble(seed_ensemble.SeedEnsemble):
    """A :class:`seed_ensemble.SeedEnsemble` flown by :func:`sticky_index`; it forgets its member at each reset."""

    def __init__(self, members: Sequence[Any]):
        super().__init__(members, "medoid")
        self.last: int | None = None
        self.switches = 0  # HL steps of this episode on which the followed member changed

    def act_normalised(self, observation: Mapping[str, np.ndarray]) -> np.ndarray:
        proposals = self.proposals(observation)
        chosen = sticky_index(proposals, self.last)
        self.switches += self.last is not None and chosen != self.last
        self.last = chosen
        self.flown[chosen] += 1
        return proposals[chosen]

    def reset(self, *args: Any) -> None:
        super().reset(*args)
        self.last, self.switches = None, 0


def load_sticky(folders: Sequence[str | Path]) -> StickyEnsemble:
    """The policies in ``folders`` as one sticky ensemble (loaded and checked as ``seed_ensemble`` loads them)."""
    return StickyEnsemble(seed_ensemble.load_ensemble(folders).members)

"""The HL success tables' protocols: which goals, how many episodes, in which conditions.

``table-tests``, ``table-noise`` and ``table-fog`` (and the sweep, and ``table-currents``) evaluate
the HL policy on the same goals: episode ``i`` of the ``k``-th area of ``AREA_ORDER`` resets with
``seed + 1000 k + i``, one seed for all, so a condition is the only thing that differs between two
tables. Each table's protocol is written here once, as a frozen dataclass, and its records say
which one ran.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

from paper_repro.config.checks import check_number, reject
from paper_repro.config.scale import by_scale
from paper_repro.config.simulator import NOISE_PRESETS, CameraConfig
from paper_repro import scenario as scenario_lib

AREA_ORDER = scenario_lib.SEEN_AREAS + scenario_lib.UNSEEN_AREAS  # area k's episodes reset from seed + 1000 k
SUCCESS_TABLE_SEED = 70_000  # differs from training's evaluation seed: the table's goals never selected the policy


@dataclasses.dataclass(frozen=True)
class SuccessTableProtocol:
    """One HL success table: conditions (noise preset, fog) and episodes per area, at each scale.

    ``noise``: a noise preset name (None: no noise, the training conditions); ``fog_density``:
    None is the training fog (``CameraConfig.fog_density``, 0.03). ``episodes_per_area`` is the
    paper-scale count, one number for every area or a count per area (the paper's fog table ran
    22 to some areas and 20 to others); ``smoke_episodes_per_area`` the smoke-scale count.
    """

    noise: str | None = None
    fog_density: float | None = None
    episodes_per_area: int | Mapping[str, int] = 20
    smoke_episodes_per_area: int = 1
    seed: int = SUCCESS_TABLE_SEED

    def __post_init__(self) -> None:
        if self.noise is not None and self.noise not in NOISE_PRESETS:
            reject(self, "noise", f"must be None or a noise preset ({', '.join(NOISE_PRESETS)})")
        if self.fog_density is not None:
            check_number(self, "fog_density", low=0.0, high=10.0)
        if isinstance(self.episodes_per_area, Mapping):
            unknown = sorted(set(self.episodes_per_area) - set(AREA_ORDER))
            if unknown or not self.episodes_per_area:
                reject(self, "episodes_per_area", f"must count episodes for goal areas of {', '.join(AREA_ORDER)}")
            if not all(isinstance(n, int) and n >= 1 for n in self.episodes_per_area.values()):
                reject(self, "episodes_per_area", "must count at least 1 episode per area (integers)")
        else:
            check_number(self, "episodes_per_area", low=1, high=100_000, integer=True)
        check_number(self, "smoke_episodes_per_area", low=1, high=100_000, integer=True)
        check_number(self, "seed", low=0, high=2**31 - 1, integer=True)

    def per_area_count(self) -> int | dict[str, int]:
        """Episodes per area at this scale, as the records' protocol writes it: one number when every
        area gets the same count at paper scale, else the count per area."""
        if isinstance(self.episodes_per_area, Mapping):
            return {a: by_scale(smoke=self.smoke_episodes_per_area, paper=n) for a, n in self.episodes_per_area.items()}
        return by_scale(smoke=self.smoke_episodes_per_area, paper=self.episodes_per_area)

    def episodes(self) -> dict[str, int]:
        """{goal area: episodes} at this scale (``AREA_ORDER`` order when one count fits all)."""
        count = self.per_area_count()
        return dict(count) if isinstance(count, dict) else {area: count for area in AREA_ORDER}

    @property
    def recorded_fog_density(self) -> float:
        """The fog the episodes meet (the training fog when ``fog_density`` is None)."""
        return CameraConfig().fog_density if self.fog_density is None else float(self.fog_density)

    @property
    def recorded_noise(self) -> str:
        return "none" if self.noise is None else self.noise

    def describe(self) -> dict[str, Any]:
        """The conditions as the records' ``protocol`` holds them."""
        return {"fog_density": self.recorded_fog_density, "noise": self.recorded_noise,
                "episodes_per_area": self.per_area_count()}


# The paper's Table "tests": 20 episodes per seen and unseen area, training conditions.
TESTS_PROTOCOL = SuccessTableProtocol()
# Its Table "tests_noise": the paper's sensor-noise preset on every sensor, training fog.
NOISE_PROTOCOL = SuccessTableProtocol(noise="paper")
# Its Table "tests_fog": fog 0.1 (training saw 0.03), noise on every sensor but the sonar, and the
# paper's own episode counts (22 where it reports x/22).
FOG_PROTOCOL = SuccessTableProtocol(noise="paper_no_sonar", fog_density=0.1, episodes_per_area={
    "near_cube": 22, "behind_cone": 22, "near_cylinder": 22,
    "behind_cube": 20, "far_behind_cone": 22, "behind_cylinder": 20})
# Beyond the paper: still-water training conditions in steady cross-currents (m/s along +y, world).
CROSS_CURRENTS = (0.2, 0.5)
CURRENTS_PROTOCOL = SuccessTableProtocol(noise="none")

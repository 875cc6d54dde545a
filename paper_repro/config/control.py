"""The PD pose controller's gains (``control/pd.py``), kept with every other value of the kit."""

from __future__ import annotations

import dataclasses

from paper_repro.config.checks import check_number


@dataclasses.dataclass(frozen=True)
class PDGains:
    """Near critically damped for the vehicle's mass plus added mass (``sim/vehicle.py``) at the
    10 Hz control rate; each is a command per unit of error (m, m/s, rad, rad/s)."""

    position: float = 1.0  # command per metre of horizontal error
    velocity: float = 0.8  # command per m/s
    depth: float = 1.0
    heave_velocity: float = 0.8
    yaw: float = 0.5  # command per rad
    yaw_rate: float = 0.3  # command per rad/s

    def __post_init__(self) -> None:
        for field in dataclasses.fields(self):
            check_number(self, field.name, low=0.0)

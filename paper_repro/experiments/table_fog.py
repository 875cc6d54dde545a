"""``table-fog``: success rates with fog 0.1 and noise on all sensors but the sonar (see ``robustness``)."""

from paper_repro.experiments.robustness import run_fog as run

__all__ = ["run"]

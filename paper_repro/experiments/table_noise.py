"""``table-noise``: the paper's sensor-noise configuration and success tables (see ``robustness``)."""

from paper_repro.experiments.robustness import run_noise as run

__all__ = ["run"]

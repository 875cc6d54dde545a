"""``table-noise``: the paper's sensor-noise configuration table and the HL success table under it.

Protocol (``config.NOISE_PROTOCOL``): the paper's sensor-noise preset on every sensor, training
fog 0.03, 20 episodes per seen and unseen area on ``table_tests``' goals (``success_tables``: the
same seed, so the same goals in every condition). Writes

  figures/table_sensor_noise.md|csv|tex   the paper's noise parameters beside the kit's ``paper`` preset
  figures/table_tests_noise.md|csv|tex    successes per area (95 % Wilson intervals), paper beside ours
  data/results/table_tests_noise.json     the per-episode records
  figures/trajectories_seen_noise.png     top-down paths to the seen goal areas
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from paper_repro.config import NOISE_PROTOCOL, NoiseConfig
from paper_repro.experiments import paper_numbers, parallel, results, success_tables
from paper_repro.report import tables

STEM = "table_tests_noise"
RESULTS_NAME = results.TABLE_TESTS_NOISE
PROTOCOL = NOISE_PROTOCOL
CONFIGURATION_STEM = "table_sensor_noise"


def noise_configuration_rows(noise: NoiseConfig = NoiseConfig.preset("paper")) -> list[list[Any]]:
    """The paper's sensor-noise table beside the values the kit's ``paper`` preset applies."""
    ours = [noise.position, noise.rotation, noise.linear_acceleration, noise.angular_velocity, noise.velocity,
            noise.sonar_add, noise.sonar_mult, noise.sonar_range, 0.0]
    return [[sensor, parameter, paper, value] for (sensor, parameter, paper), value
            in zip(paper_numbers.SENSOR_NOISE, ours)]


def write_noise_configuration() -> dict[str, Path]:
    notes = ["Gaussian white noise on pose, IMU and DVL (composer observable corruptors); sonar: HoloOcean's "
             "ImagingSonar noise in its order (per return an exponential range shift, always farther, dimmed by "
             "exp(-X / sigma); per bin the mean times 0.5 + N(0, sigma_mult); then Rayleigh speckle scaled by "
             "(r / Rmax)^2), see paper_repro/sim/noise.py."]
    return tables.write_table(CONFIGURATION_STEM, ["Sensor", "Parameter", "Paper", "Kit preset 'paper'"],
                              noise_configuration_rows(), caption="AUV sensor noise parameters", notes=notes)


def run(record: bool = False, workers: int | None = None) -> dict[str, Any]:
    """``table-noise``: the configuration table and the success table under the paper's noise
    (``workers`` processes, default one per core)."""
    parallel.check_workers(workers)
    configuration = write_noise_configuration()
    records = success_tables.evaluate_protocol(PROTOCOL, STEM if record else None, workers=workers)
    out = success_tables.write_condition(STEM, RESULTS_NAME, PROTOCOL, records, paper_numbers.TESTS_NOISE,
                                         "HL success rates with the paper's sensor noise (paper vs ours)",
                                         "trajectories_seen_noise.png", "Seen goal areas, sensor noise")
    out["configuration"] = configuration
    success_tables.print_counts(out["counts"])
    return out

"""The paper's robustness section: the shipped HL policy under sensor noise and under fog.

Both tests reuse the success-table protocol of ``table_tests`` (the same goals, drawn from
the same seed, in every condition) and change only the conditions:

- ``table-noise``: the paper's sensor-noise preset on every sensor (its Table
  "sensor_noise", which we also write from the kit's preset), training fog 0.03;
  20 episodes per area.
- ``table-fog``: fog 0.1 (training saw 0.03) and the noise preset on every sensor but the
  sonar; the paper ran 22 episodes to the seen areas and behind the cone, 20 elsewhere,
  and so do we.

Each writes its table (md/csv/tex, paper beside ours, 95 % Wilson intervals), the raw
per-episode records in ``data/results/`` and a top-down figure of the seen-goal paths.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping, Sequence

from paper_repro import paths
from paper_repro.config import NoiseConfig, by_scale
from paper_repro.experiments import paper_numbers, parallel, results, table_tests
from paper_repro.report import tables

# Per-area episode counts of the paper's fog table (22 where it reports x/22).
FOG_EPISODES = {"near_cube": 22, "behind_cone": 22, "near_cylinder": 22,
                "behind_cube": 20, "far_behind_cone": 22, "behind_cylinder": 20}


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
    return tables.write_table("table_sensor_noise", ["Sensor", "Parameter", "Paper", "Kit preset 'paper'"],
                              noise_configuration_rows(), caption="AUV sensor noise parameters", notes=notes)


def evaluate_condition(episodes: Mapping[str, int], fog_density: float | None, noise: str, name: str,
                       record: bool = False, *, current: tuple[float, float, float] | None = None,
                       workers: int | None = 1, policy: str | Path | None = None) -> list[Any]:
    """Episodes of the shipped HL policy (or the one in the folder ``policy``) per area (counts may
    differ per area) in one condition (fog, noise preset, and a water current in m/s, world frame,
    if given), in ``workers`` processes.

    Area number ``k`` of ``table_tests``' seen + unseen list uses the seeds ``table_tests``
    uses for it, so every condition meets the same goals.
    """
    return table_tests.evaluate_episodes(episodes, fog_density, noise, table_tests.SEED, name if record else None,
                                         workers=workers, current=current, policy=policy)


def _write(stem: str, records: Sequence[Any], paper: Mapping, caption: str, conditions: dict,
           figure: str, figure_title: str) -> dict[str, Any]:
    raw = {"protocol": {"seed": table_tests.SEED, **conditions}, "ll_controller": table_tests.ll_controller_name(),
           "records": [r.as_dict() if hasattr(r, "as_dict") else r for r in records]}
    written_results = results.write(f"{stem}.json", raw, default=str)
    notes = [f"Ours: the shipped HL policy, conditions {conditions}; goals drawn from seed {table_tests.SEED} as "
             f"in table_tests (the same goals in every condition)."]
    written = table_tests.write_success_table(stem, records, paper, caption, notes)
    picture = table_tests.trajectory_figure(records, table_tests.SEEN, figure_title, paths.figures_dir() / figure)
    return {"records": written_results, "table": written, "figure": picture, "counts": table_tests.counts(records)}


def run_noise(record: bool = False, workers: int | None = None) -> dict[str, Any]:
    """``table-noise``: the configuration table and the success table under the paper's noise
    (``workers`` processes, default one per core)."""
    parallel.check_workers(workers)
    configuration = write_noise_configuration()
    n = by_scale(smoke=1, paper=20)
    areas = table_tests.SEEN + table_tests.UNSEEN
    records = evaluate_condition({a: n for a in areas}, None, "paper", "table_tests_noise", record, workers=workers)
    out = _write("table_tests_noise", records, paper_numbers.TESTS_NOISE,
                 "HL success rates with the paper's sensor noise (paper vs ours)",
                 {"fog_density": 0.03, "noise": "paper", "episodes_per_area": n},
                 "trajectories_seen_noise.png", "Seen goal areas, sensor noise")
    out["configuration"] = configuration
    _print(out["counts"])
    return out


def run_fog(record: bool = False, workers: int | None = None) -> dict[str, Any]:
    """``table-fog``: fog 0.1 with noise on every sensor but the sonar (``workers``: as table-noise)."""
    parallel.check_workers(workers)
    episodes = {a: by_scale(smoke=1, paper=n) for a, n in FOG_EPISODES.items()}
    records = evaluate_condition(episodes, 0.1, "paper_no_sonar", "table_tests_fog", record, workers=workers)
    out = _write("table_tests_fog", records, paper_numbers.TESTS_FOG,
                 "HL success rates with fog 0.1 and sensor noise except the sonar's (paper vs ours)",
                 {"fog_density": 0.1, "noise": "paper_no_sonar", "episodes_per_area": episodes},
                 "trajectories_seen_fog.png", "Seen goal areas, fog 0.1 + noise")
    _print(out["counts"])
    return out


def _print(counts: Mapping[str, tuple[int, int]]) -> None:
    for area, (successes, total) in counts.items():
        print(f"  {area:16s} {table_tests.cell(successes, total)}")

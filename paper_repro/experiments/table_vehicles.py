"""``table-vehicles``: the two vehicle presets side by side, the evidence for the paper tables' choice.

The HL's subgoal bound (1.9 m per 0.5 s HL step) means a different thing on each vehicle: the
"holoocean" preset (its engine's damping, terminal ~7 m/s) can cover it, the "fossen" one (a real
vehicle's damping, ~0.9 m/s) cannot. Per preset (``sim/vehicle.DYNAMICS``) this measures:

* the open-loop response to a full command on each axis from rest: terminal speed and 10-90 %
  rise time; and the time a 20 deg roll takes to settle under 0.5 deg;
* the shipped LL policy of that preset (``control/learned.checkpoint_name``): the paper's 20-goal
  test from rest, the env steps to its first 20/20 (its progress.csv), and the tracking protocol's
  three re-issued commands (``agents/low_level/tracking.py``) against PD on the same vehicle.

  figures/table_vehicles.md|csv|tex   the comparison
  data/results/vehicles.json          every number behind it
"""

from __future__ import annotations

from typing import Any

import numpy as np

from paper_repro import geometry, paths, scenario
from paper_repro.config import DYNAMICS_PRESETS, TESTS_PROTOCOL, LowLevelTrainConfig, SimConfig
from paper_repro.experiments import results
from paper_repro.report import tables

STEM = "table_vehicles"
RESULTS_NAME = results.VEHICLES
AXES = {"surge": (0, "m/s"), "sway": (1, "m/s"), "heave": (2, "m/s"), "yaw": (3, "rad/s")}
RESPONSE_SECONDS = 20.0
ROLL_START_DEG, ROLL_SETTLED_DEG = 20.0, 0.5


def step_response(dynamics: str, axis: str) -> dict[str, float | None]:
    """Full command on one axis from rest in open water: terminal speed and 10-90 % rise time.

    A run whose physics blows up (HoloOcean's yaw: its angular damping alone lets a full yaw command
    spin the vehicle faster than the 50 Hz physics integrates) reports ``unstable_after_s`` and the
    last speed it had instead of a terminal speed.
    """
    from dm_control.rl.control import PhysicsError

    from paper_repro.sim.task import make_environment

    index, _ = AXES[axis]
    env = make_environment(scenario.OPEN_WATER, SimConfig(dynamics=dynamics), seed=0)
    env.reset()
    command = np.zeros(4)
    command[index] = 1.0
    dt = env.control_timestep()
    speeds = []
    for _ in range(int(round(RESPONSE_SECONDS / dt))):
        try:
            env.step(command)
        except PhysicsError:
            return {"terminal": None, "rise_time_s": None, "unstable_after_s": len(speeds) * dt,
                    "last_speed": float(abs(speeds[-1])) if speeds else 0.0}
        nu = env.task.auv.body_velocity(env.physics)
        speeds.append(nu[5] if axis == "yaw" else nu[index])
    speeds = np.abs(np.array(speeds))
    terminal = float(speeds[-1])
    rise = (np.argmax(speeds >= 0.9 * terminal) - np.argmax(speeds >= 0.1 * terminal)) * dt
    return {"terminal": terminal, "rise_time_s": float(rise)}


def roll_settling_time(dynamics: str) -> float | None:
    """Seconds until a 20 deg roll stays under 0.5 deg (None: not within RESPONSE_SECONDS)."""
    from paper_repro.sim.task import make_environment

    env = make_environment(scenario.OPEN_WATER, SimConfig(dynamics=dynamics), seed=0)
    env.task.start_pose = np.array([*scenario.OPEN_WATER.start_position, np.deg2rad(ROLL_START_DEG), 0.0, 0.0])
    env.reset()
    dt = env.control_timestep()
    rolls = []
    for _ in range(int(round(RESPONSE_SECONDS / dt))):
        env.step(np.zeros(4))
        rolls.append(abs(np.rad2deg(geometry.mat_to_euler(env.task.auv.rotation(env.physics))[0])))
    above = np.nonzero(np.array(rolls) >= ROLL_SETTLED_DEG)[0]
    if above.size and above[-1] == len(rolls) - 1:
        return None
    return float((above[-1] + 1) * dt) if above.size else 0.0


def ll_evidence(dynamics: str, workers: int | None = 1) -> dict[str, Any] | None:
    """The shipped LL policy of a preset on the 20-goal test and the three tracking commands (None if
    no policy is shipped for it), their episodes in ``workers`` processes."""
    from paper_repro.agents.low_level import evaluation, tracking
    from paper_repro.control import learned
    from paper_repro.experiments import parallel, table_ll, table_ll_tracking

    if not learned.shipped_checkpoint_exists(dynamics):
        return None
    folder = learned.shipped_checkpoint_dir(dynamics)
    cfg = LowLevelTrainConfig().for_dynamics(dynamics)
    summary = evaluation.summarize(table_ll.evaluate_checkpoint(keep_path=False, workers=workers, dynamics=dynamics))
    progress = folder / "progress.csv"
    rows = results.ll_progress(progress) if progress.exists() else []
    first = table_ll.first_perfect_step(rows, cfg.eval_episodes)
    wall = next((r["wall_clock_s"] for r in rows if r["env_steps"] == first), None)
    specs = [table_ll_tracking.TrackingRun(name, command=c.name, dynamics=dynamics, rounded=False)
             for name in ("learned", "pd") for c in tracking.COMMANDS[:3]]
    runs = parallel.run_episodes(table_ll_tracking.tracking_run, specs, table_ll_tracking.TrackingWorker,
                                 workers=workers, desc=f"tracking ({dynamics})",
                                 name=lambda s: f"{s.controller} on {s.command}")
    commands: dict[str, dict[str, Any]] = {"learned": {}, "pd": {}}
    for spec, run in zip(specs, runs):
        commands[spec.controller][spec.command] = {k: v for k, v in run.items() if k != "controller"}
    return {"checkpoint": paths.portable(folder), "protocol": summary, "first_perfect_step": first,
            "first_perfect_wall_clock_s": wall, "tracking": commands}


def hl_evidence(dynamics: str, workers: int | None = 1) -> dict[str, Any] | None:
    """The HL policy trained on a preset (``experiments/vehicle_hl``; the default preset's is the
    paper's) on table_tests' goals and seeds, training conditions: successes per area and the mean
    path length of the successful episodes (None if no HL policy is shipped for the preset). The
    default preset's episodes are table_tests' own (same policy, goals and seeds), read, not rerun."""
    from paper_repro.agents.high_level import checkpoint
    from paper_repro.experiments import success_tables, vehicle_hl

    folder = vehicle_hl.shipped_dir(dynamics)
    if not (folder / checkpoint.POLICY_FILE).exists():
        return None
    n = TESTS_PROTOCOL.per_area_count()
    records = _table_tests_records(n) if dynamics == SimConfig().dynamics else None
    if records is None:
        records = [r.as_dict() for r in success_tables.evaluate_protocol(TESTS_PROTOCOL, workers=workers, policy=folder,
                                                                         dynamics=dynamics)]
    per_area = {}
    for area, (successes, episodes) in success_tables.counts(records).items():
        lengths = [r["path_length"] for r in records if r["goal_area"] == area and r["success"]]
        per_area[area] = {"successes": successes, "episodes": episodes,
                          "mean_path_length_m": float(np.mean(lengths)) if lengths else None}
    return {"policy": paths.portable(folder), "episodes_per_area": n, "seed": TESTS_PROTOCOL.seed, "areas": per_area}


def _table_tests_records(episodes_per_area: int) -> list[dict[str, Any]] | None:
    """table_tests' records at this scale, if they were made with this protocol (else None)."""
    raw = results.read(results.TABLE_TESTS)
    if raw is None or raw["protocol"].get("episodes_per_area") != episodes_per_area \
            or raw["protocol"].get("seed") != TESTS_PROTOCOL.seed:
        return None
    return raw["records"]


def measure(presets: tuple[str, ...] = DYNAMICS_PRESETS, workers: int | None = 1) -> dict[str, Any]:
    """Everything the table shows, per preset (the LL and HL episodes in ``workers`` processes)."""
    out = {}
    for dynamics in presets:
        out[dynamics] = {
            "response": {axis: step_response(dynamics, axis) for axis in AXES},
            "roll_settling_s": roll_settling_time(dynamics),
            "ll": ll_evidence(dynamics, workers),
            "hl": hl_evidence(dynamics, workers),
        }
    return {"default": SimConfig().dynamics, "presets": out}


def _course(run: dict) -> str:
    """A tracking run's course error, or a dash for records made before it was measured."""
    value = run.get("course_error_deg")
    return "—" if value is None else f"{value:+.1f}"


def rows(records: dict[str, Any]) -> list[list[Any]]:
    """One row per quantity, one column per preset."""
    presets = list(records["presets"])
    body: list[list[Any]] = []

    def add(label: str, value) -> None:
        body.append([label, *[value(records["presets"][p]) for p in presets]])

    def response(axis: str, key: str, unit: str):
        def cell(r):
            value = r["response"][axis]
            if value["terminal"] is None:
                return f"unstable after {value['unstable_after_s']:.1f} s ({value['last_speed']:.0f} {unit})"
            return value[key]
        return cell

    for axis, (_, unit) in AXES.items():
        add(f"terminal {axis} speed ({unit})", response(axis, "terminal", unit))
        add(f"{axis} rise time 10-90 % (s)", response(axis, "rise_time_s", unit))
    add(f"roll {ROLL_START_DEG:g} deg settles under {ROLL_SETTLED_DEG:g} deg (s)",
        lambda r: r["roll_settling_s"] if r["roll_settling_s"] is not None else f"> {RESPONSE_SECONDS:g}")

    def ll(key):
        return lambda r: key(r["ll"]) if r["ll"] else "no LL shipped"

    add("LL 20-goal test from rest (reached)", ll(lambda e: f"{e['protocol']['successes']}/{e['protocol']['episodes']}"))
    add("LL env steps to first 20/20", ll(lambda e: e["first_perfect_step"] if e["first_perfect_step"] else "not reached"))
    for command in ("forward 1.9", "forward 1.0", "oblique 1.9, 0.8"):
        add(f"'{command}' re-issued: max abs yaw (deg), learned / PD",
            ll(lambda e, c=command: f"{e['tracking']['learned'][c]['max_abs_yaw_deg']:.1f} / "
                                    f"{e['tracking']['pd'][c]['max_abs_yaw_deg']:.1f}"))
        add(f"'{command}': progress (m), learned / PD",
            ll(lambda e, c=command: f"{e['tracking']['learned'][c]['progress_m']:.2f} / "
                                    f"{e['tracking']['pd'][c]['progress_m']:.2f}"))
        add(f"'{command}': lateral drift (m), learned / PD",
            ll(lambda e, c=command: f"{e['tracking']['learned'][c]['max_cross_track_m']:.2f} / "
                                    f"{e['tracking']['pd'][c]['max_cross_track_m']:.2f}"))
    # Where the oblique command's drift comes from: a straight run at the wrong angle shows it here.
    add("'oblique 1.9, 0.8': course error (deg), learned / PD",
        ll(lambda e: " / ".join(_course(e["tracking"][name]["oblique 1.9, 0.8"]) for name in ("learned", "pd"))))

    def hl(area: str, key: str):
        def cell(r):
            if not r.get("hl"):
                return "no HL trained (make train-hl-vehicle)"
            a = r["hl"]["areas"][area]
            if key == "successes":
                return f"{a['successes']}/{a['episodes']}"
            return a["mean_path_length_m"] if a["mean_path_length_m"] is not None else "none reached"
        return cell

    seen, unseen = scenario.SEEN_AREAS, scenario.UNSEEN_AREAS
    for area in seen + unseen:
        add(f"HL reached, {area} ({'seen' if area in seen else 'unseen'})", hl(area, "successes"))
    for area in seen:
        add(f"HL mean path length to {area} (m)", hl(area, "length"))
    return body


def write(records: dict[str, Any]) -> dict[str, Any]:
    presets = list(records["presets"])
    header = ["quantity", *[f"{p}{' (default)' if p == records['default'] else ''}" for p in presets]]
    notes = [f"Open loop: a full command on one axis from rest for {RESPONSE_SECONDS:g} s in open water (yaw: yaw rate).",
             "LL rows: the shipped policy of each preset; tracking commands re-issued every 0.5 s for 8 s through "
             "paper_repro/HighLevel-v0 (agents/low_level/tracking.py), PD on the same vehicle."]
    notes.append("HL rows: the HL policy trained on each preset (the default's is the paper's; the other's "
                 "`make train-hl-vehicle`: the same demos protocol, RLPD settings and pretrained trunk) on "
                 "table_tests' goals and seeds, fog 0.03, no noise; path length: mean over the reached episodes.")
    written = tables.write_table(STEM, header, rows(records), caption="The two vehicle presets", notes=notes)
    return {"tables": written, "results": results.write(RESULTS_NAME, records, indent=1)}


def run(workers: int | None = None) -> dict[str, Any]:
    """Measure both presets (``workers`` processes, default one per core) and write the table."""
    from paper_repro.experiments import parallel

    parallel.check_workers(workers)
    records = measure(workers=workers)
    written = write(records)
    for path in [*written["tables"].values(), written["results"]]:
        print(f"  wrote {path}")
    return records

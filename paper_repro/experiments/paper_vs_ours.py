"""The notebooks' closing cells: the paper's number, ours, and the command that regenerates ours.

Ours is always read from what the kit wrote (``data/results/*.json`` of a paper-scale run,
through ``results.read_paper_scale``, or the environments' own spaces), never typed in; the paper's comes from
``paper_numbers``, the one place its numbers are transcribed. A results file that is not
there yet gives "not produced yet" and the command that makes it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

from paper_repro.experiments import paper_numbers, results

MISSING = "not produced yet"


@dataclass(frozen=True)
class Claim:
    """One number of the paper beside the kit's."""

    what: str
    paper: str
    ours: str
    command: str


def _count(successes: int, episodes: int) -> str:
    return f"{successes}/{episodes}"


def observation_claims() -> list[Claim]:
    """The MDPs' observation sizes, ours read from the registered environments' spaces."""
    import gymnasium as gym

    from paper_repro.envs import registration

    registration.register_envs()
    hl = gym.make(registration.HIGH_LEVEL_ID, controller="pd")
    ll = gym.make(registration.LOW_LEVEL_ID)
    try:
        ll_size = sum(space.shape[0] for space in ll.observation_space.spaces.values())
        ours = {"camera": hl.observation_space["camera"].shape, "sonar": hl.observation_space["sonar"].shape,
                "HL state": hl.observation_space["state"].shape, "LL state": (ll_size,)}
    finally:
        hl.close()
        ll.close()
    return [Claim(f"{name} observation", "x".join(map(str, shape)), "x".join(map(str, ours[name])),
                  "python -m paper_repro info")
            for name, shape in paper_numbers.OBSERVATIONS.items()]


def low_level_claims() -> list[Claim]:
    raw = results.read_paper_scale(results.LL_EVAL)
    ours = _count(raw["summary"]["successes"], raw["summary"]["episodes"]) if raw else MISSING
    return [Claim("LL goals held (20 cm, 11 deg)", _count(*paper_numbers.LOW_LEVEL), ours, "make table-ll")]


def demonstration_claims() -> list[Claim]:
    demos = results.read_paper_scale(results.DEMOS_SUMMARY)
    expert = results.read_paper_scale(results.EXPERT_SUCCESS)
    return [Claim("demonstrations recorded", str(paper_numbers.DEMONSTRATIONS),
                  str(demos["demos"]) if demos else MISSING, "make demos"),
            Claim("scripted expert's successes (ours only)", "-",
                  _count(expert["successes"], expert["episodes"]) if expert else MISSING, "make expert-success")]


def _success_claims(name: str, paper: Mapping[str, Mapping[str, tuple[int, int]]], command: str,
                    condition: str) -> list[Claim]:
    """One claim per goal area of an HL success table (seen, then unseen)."""
    from paper_repro.experiments import success_tables

    raw = results.read_paper_scale(name)
    ours = success_tables.counts(raw["records"]) if raw else {}
    claims = []
    for kind, areas in (("seen", success_tables.SEEN), ("unseen", success_tables.UNSEEN)):
        for area in areas:
            value = _count(*ours[area]) if area in ours else MISSING
            claims.append(Claim(f"HL {condition}: {area} ({kind})", _count(*paper[kind][success_tables.COLUMN[area]]),
                                value, command))
    return claims


def tests_claims() -> list[Claim]:
    return _success_claims(results.TABLE_TESTS, paper_numbers.TESTS, "make table-tests", "no noise")


def noise_claims() -> list[Claim]:
    return _success_claims(results.TABLE_TESTS_NOISE, paper_numbers.TESTS_NOISE, "make table-noise", "sensor noise")


def fog_claims() -> list[Claim]:
    return _success_claims(results.TABLE_TESTS_FOG, paper_numbers.TESTS_FOG, "make table-fog", "fog 0.1 + noise")


def _percent_longer(ours: float | None, reference: float | None) -> str:
    return MISSING if ours is None or reference is None else f"{100 * (ours / reference - 1):+.1f} %"


def trajectory_claims() -> list[Claim]:
    """Per trajectory goal: how much longer the learned path is than RRT* + PD's (paper vs ours)."""
    from paper_repro.experiments import table_trajectory

    raw = results.read_paper_scale(table_trajectory.RESULTS_NAME)
    stats = table_trajectory.summarize(raw) if raw else {}
    claims = []
    for goal, (paper_rrt, *_) in paper_numbers.TRAJECTORY_RRT_STAR.items():
        paper_learned = paper_numbers.TRAJECTORY_LEARNED[goal][0]
        learned, rrt = stats.get(("learned", goal), {}), stats.get(("rrt_star", goal), {})
        claims.append(Claim(f"learned path vs RRT* + PD, {goal}", _percent_longer(paper_learned, paper_rrt),
                            _percent_longer(learned.get("avg"), rrt.get("avg")), "make table-trajectory"))
    return claims


def generalisation_claims() -> list[Claim]:
    """Beyond the paper: each policy on the paper's unseen areas, their occluded variants and the
    held-out layouts (the paper has numbers for the first only)."""
    from paper_repro.experiments import table_generalisation as tg

    raw = results.read_paper_scale(results.TABLE_GENERALISATION)
    records = raw["records"] if raw else []
    paper_unseen = {"behind_cube": paper_numbers.TESTS["unseen"]["Near Cube"],
                    "behind_cylinder": paper_numbers.TESTS["unseen"]["Near Cylinder"]}
    claims = []
    for key in ("behind_cube", "behind_cylinder", "behind_cube_occluded", "behind_cylinder_occluded", "held_out",
                "held_out_capsule", "held_out_dense"):
        paper = _count(*paper_unseen[key]) if key in paper_unseen else "-"
        for policy in ("paper", *tg.VARIANTS):
            chosen = tg.groups([r for r in records if r["policy"] == policy]).get(key, [])
            s = tg.summary(chosen)
            ours = _count(s["successes"], s["episodes"]) if chosen else MISSING
            claims.append(Claim(f"{tg.row_label(key)}, {policy} policy", paper, ours, "make table-generalisation"))
    return claims


# Notebook stem -> the claims its closing cell shows (the quickstart shows the headline of each).
CLAIMS: dict[str, tuple[Callable[[], list[Claim]], ...]] = {
    "00_quickstart": (low_level_claims, tests_claims, trajectory_claims),
    "01_simulator": (observation_claims,),
    "02_low_level_sac_her": (low_level_claims,),
    "03_demonstrations": (demonstration_claims,),
    "04_high_level_rlpd": (tests_claims,),
    "05_rrt_star_baseline": (trajectory_claims,),
    "06_noise_and_fog": (noise_claims, fog_claims),
    "07_generalisation": (generalisation_claims,),
}


def claims(notebook: str) -> list[Claim]:
    """Every claim a notebook closes with."""
    try:
        makers = CLAIMS[notebook]
    except KeyError:
        raise KeyError(f"no closing claims for notebook {notebook!r}; known: {', '.join(CLAIMS)}") from None
    return [claim for make in makers for claim in make()]


def closing_markdown(notebook: str) -> str:
    """The closing cell's table: what, the paper's number, ours, the command that regenerates ours."""
    from paper_repro.report import tables

    rows = [[c.what, c.paper, c.ours, f"`{c.command}`"] for c in claims(notebook)]
    return tables.to_markdown(["", "paper", "ours (from the kit's results files)", "regenerate with"], rows,
                              notes=["Ours is read from `data/results/` (shipped, paper scale) at the time this "
                                     "cell runs; the command rewrites it."])


def our_figure_path(label: str):
    """Our file for a paper figure: this scale's if drawn, else the committed paper-scale one."""
    from pathlib import Path

    from paper_repro import paths
    from paper_repro.experiments import paper_item

    name = Path(paper_item(label).outputs[0]).name
    for folder in (paths.figures_dir(), paths.root() / "figures", paths.shipped_figures_dir()):
        if (folder / name).exists():
            return folder / name
    return None


def _wrapped(text: str, width: int, scale: float = 0.5) -> list[str]:
    from paper_repro.report import plots

    lines, line = [], ""
    for word in text.split():
        trial = f"{line} {word}".strip()
        if line and plots.text_size(trial, scale)[0] > width:
            lines.append(line)
            trial = word
        line = trial
    return lines + [line] if line else lines


def beside_paper(label: str, ours=None, panel_width: int = 340):
    """The paper's figure (its caption: the LaTeX source ships no image files) beside ours:
    ``ours`` (a BGR image drawn just now) or else our figure file."""
    import cv2
    import numpy as np

    from paper_repro.experiments import paper_item
    from paper_repro.report import plots

    item = paper_item(label)
    if ours is None:
        path = our_figure_path(label)
        ours = cv2.imread(str(path)) if path is not None else None
    if ours is None:
        ours = plots.canvas(400, 120)
        plots.put_text(ours, f"not drawn yet: make {item.target}", (10, 60))
    text = [f"Paper, {label}:", *_wrapped(f'"{item.caption}"', panel_width - 20),
            "", *_wrapped("The paper's LaTeX source has no image file for this figure, so its caption "
                          "stands in for it. Ours, on the right, is drawn by", panel_width - 20, 0.42),
            *item.function.replace(":", " :").split(), f"(make {item.target}).", "",
            *_wrapped(f"file: {item.outputs[0]}", panel_width - 20, 0.42)]
    left = plots.canvas(panel_width, max(ours.shape[0], 40 + 22 * len(text)), (245, 245, 245))
    for i, line in enumerate(text):
        plots.put_text(left, line, (10, 30 + 22 * i), scale=0.5 if i == 0 else 0.42)
    return plots.stack([left, np.asarray(ours)], vertical=False, gap=8)

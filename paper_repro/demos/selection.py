"""Which demonstrations HL training learns from: ``expert``, ``human``, ``mixed``, or a folder.

``make train-hl ARGS=--demos human|expert|mixed`` picks the scripted expert's dataset
(``make demos``), the people's (``make teleop``), or both in one list; any other value is a
dataset folder, as before, and a list of folders (from Python) is their episodes in one list. A
chosen dataset that is missing or holds no successful episode is an error naming the command that
records it, never a silent fall back to the other kind.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

from paper_repro.config import ConfigError
from paper_repro.demos import dataset as ds

CHOICES = ("expert", "human", "mixed")
DEFAULT = "expert"
RECORDED_BY = {"expert": "`make demos`", "human": "`make teleop` (a person, in a browser)"}


class DemoSelectionError(FileNotFoundError):
    """The chosen demonstrations are not on disk (or hold no successful episode)."""


def folders(choice: str | Path | Sequence[str | Path] | None) -> dict[str, Path]:
    """{source: folder} for a choice (None: the expert's); a path is its own single folder, a list of
    paths their folders in order."""
    choice = DEFAULT if choice is None else choice
    if isinstance(choice, (list, tuple)):
        if not choice:
            raise DemoSelectionError("--demos: an empty list of demo folders; give at least one")
        return {f"path {i + 1}": Path(folder) for i, folder in enumerate(choice)}
    if str(choice) in CHOICES:
        sources = ("expert", "human") if choice == "mixed" else (str(choice),)
        where = {"expert": ds.default_demo_path, "human": ds.default_human_path}
        return {source: where[source]() for source in sources}
    return {"path": Path(choice)}


def check_folders(choice: str | Path | Sequence[str | Path] | None) -> None:
    """Each chosen folder exists and holds episode files (nothing is loaded); else an error naming it."""
    for source, folder in folders(choice).items():
        _check_folder(choice, source, folder)


def _check_folder(choice, source: str, folder: Path) -> None:
    if not folder.is_dir():
        raise DemoSelectionError(f"{_named(choice, source, folder)} do not exist; record them with {_how(source)}")
    if not ds.episode_files(folder):
        raise DemoSelectionError(f"{_named(choice, source, folder)} are empty (no episode files); record them with "
                                 f"{_how(source)}")


def _named(choice, source: str, folder: Path) -> str:
    return f"--demos {name(choice)}: the {source} demonstrations at {folder}"


def _how(source: str) -> str:
    return RECORDED_BY.get(source, "`make demos` or `make teleop --out`")


def load(choice: str | Path | Sequence[str | Path] | None) -> tuple[list[ds.Episode], dict]:
    """The successful episodes of the chosen demos, and facts about them for the run's record."""
    episodes: list[ds.Episode] = []
    for source, folder in folders(choice).items():
        _check_folder(choice, source, folder)
        kept = ds.load_dataset(folder, successful_only=True)
        if not kept:
            raise DemoSelectionError(f"{_named(choice, source, folder)} are empty of successes (HL training learns "
                                     f"from successful episodes only); record more with {_how(source)}")
        episodes += kept
    stats = ds.statistics(episodes)
    return episodes, {"selection": name(choice), "path": ", ".join(str(f) for f in folders(choice).values()),
                      "episodes": stats["episodes"], "transitions": stats["transitions"],
                      "by_source": stats["by_source"], "ll_controllers": stats["ll_controllers"],
                      "subgoal_references": stats["subgoal_references"]}


def name(choice: str | Path | Sequence[str | Path] | None) -> str:
    """The choice as the run records it: a list of folders joined by " + "."""
    if isinstance(choice, (list, tuple)):
        return " + ".join(str(folder) for folder in choice)
    return str(choice or DEFAULT)


def check_same(saved: dict, choice: str | Path | Sequence[str | Path] | None, run: str | Path = "the run") -> None:
    """A resumed run keeps the demos it cached: refuse an explicit ``--demos`` that names others
    (runs from before the choice existed carry no ``selection`` and are not checked)."""
    if choice is not None and saved.get("selection", name(choice)) != name(choice):
        raise ConfigError(f"{run} learns from the demos {saved['selection']!r}; --demos {name(choice)} would change "
                          "them: pass --fresh to start over with them")

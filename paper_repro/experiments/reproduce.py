"""``reproduce``: every table and figure of the paper, in order, from what is built so far.

A step is one experiment module's ``run()``: called without arguments, it reads the scale from
``config`` and writes its outputs through ``paths``. A step whose module does not exist yet is
reported as "not built yet" with the issue that builds it; it is not a failure. A step that
exists but raises is a failure, and the command exits non-zero after trying the others.

To add a step, add one line to ``STEPS`` (order matters: figures come last). It becomes a
command too: ``python -m paper_repro <name>``.
"""

from __future__ import annotations

import traceback
from dataclasses import dataclass
from typing import Sequence

from paper_repro import targets
from paper_repro.config import ConfigError
from paper_repro.validate import DataError


@dataclass(frozen=True)
class Step:
    name: str
    target: str  # "package.module:function", called with no arguments
    issue: int  # the issue that builds it
    help: str
    parallel: bool = False  # runs episodes: takes ``workers`` (and its command ``--workers``)


STEPS: tuple[Step, ...] = (
    Step("table-ll", "paper_repro.experiments.table_ll:run", 4,
         "low-level SAC+HER on 20 random goals, 20 cm / 11 deg (paper: 20/20)", parallel=True),
    Step("table-trajectory", "paper_repro.experiments.table_trajectory:run", 5,
         "trajectory lengths: RRT* + PD waypoint follower vs ours", parallel=True),
    Step("table-tests", "paper_repro.experiments.table_tests:run", 7,
         "high-level success rates to seen and unseen goal areas", parallel=True),
    Step("table-noise", "paper_repro.experiments.table_noise:run", 8,
         "high-level success rates with sensor noise", parallel=True),
    Step("table-fog", "paper_repro.experiments.table_fog:run", 8,
         "high-level success rates in fog 0.1 (trained at 0.03)", parallel=True),
    Step("table-currents", "paper_repro.experiments.table_currents:run", 14,
         "high-level success rates in 0.2 and 0.5 m/s cross-currents (beyond the paper)", parallel=True),
    Step("table-vehicles", "paper_repro.experiments.table_vehicles:run", 14,
         "the two vehicle presets: response, LL training and tracking (which one the tables use)",
         parallel=True),
    Step("figures", "paper_repro.experiments.figures:run", 8,
         "every figure of the paper (PNG, OpenCV)"),
    Step("readme", "paper_repro.experiments.readme_results:run", 8,
         "rewrite the README's generated results section from the tables and figures"),
)


def is_built(step: Step) -> bool:
    """Whether the step's module exists (found by file; nothing is imported)."""
    return targets.exists(step.target)


def run_step(step: Step, workers: int | None = None) -> None:
    """Import the step's module and call its function (raises whatever it raises); a step that
    runs episodes gets ``workers`` (None: one per core)."""
    function = targets.resolve(step.target)
    function(workers=workers) if step.parallel else function()


def attempt(step: Step, workers: int | None = None) -> str | None:
    """Run one step; None when it succeeded, else the traceback (a failure never stops the rest)."""
    try:
        run_step(step, workers)
    except (ConfigError, DataError) as error:  # the kit's own errors: one line, as the CLI prints them
        return f"error: {error}"
    except SystemExit as error:
        if error.code:
            return traceback.format_exc()
    except Exception:  # noqa: BLE001 - reported, then the next step runs
        return traceback.format_exc()
    return None


def main(steps: Sequence[str] | None = None, workers: int | None = None) -> None:
    """Run the chosen steps (default: all) in order, each evaluation's episodes in ``workers``
    processes (default: one per core); exit non-zero if a built step failed."""
    from tqdm import tqdm

    known = {step.name: step for step in STEPS}
    unknown = [name for name in steps or () if name not in known]
    if unknown:
        raise SystemExit(f"unknown step(s): {', '.join(unknown)}; known: {', '.join(known)}")
    chosen = [step for step in STEPS if not steps or step.name in steps]

    done, missing, failed = [], [], []
    with tqdm(chosen, desc="reproduce", unit="step") as progress:
        for step in progress:
            progress.set_postfix_str(step.name)
            if not is_built(step):
                progress.write(f"not built yet: {step.name} (issue {step.issue})")
                missing.append(step.name)
                continue
            error = attempt(step, workers)
            if error:
                progress.write(f"failed: {step.name}\n{error}")
                failed.append(step.name)
            else:
                progress.write(f"done: {step.name}")
                done.append(step.name)

    print(f"reproduce summary: {len(done)} done, {len(failed)} failed, "
          f"{len(missing)} not built yet")
    for label, names in (("done", done), ("failed", failed), ("not built yet", missing)):
        if names:
            print(f"  {label}: {', '.join(names)}")
    if failed:
        raise SystemExit(f"reproduce: {len(failed)} step(s) failed: {', '.join(failed)}")

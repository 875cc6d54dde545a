"""``table-seed-ensembles`` (beyond the paper): do the RLPD seeds of one pipeline, flown together, meet
issue 16's targets that no seed meets alone?

``table-colours``' seed table shows every randomised pipeline's seeds missing different areas: one
colour-twin seed clips the cube beside the near goal, another flies into the capsule behind the
cylinder, and none meets all eight targets. If the seeds fail where they disagree, a vote among
them should fly past what each gets wrong. This table flies each pipeline's seeds as seed ensembles
(``agents.high_level.seed_ensemble``: each member proposes its subgoal, the medoid flies), on
``table-colours``' episodes of the generalisation benchmark's sets (a)-(c), and puts each beside its
members' own records from ``table-colours``:

* each variant's seeds in order, in disjoint groups of ``ENSEMBLE_SIZE`` (0-2, 3-5, ...; the rest
  left out), so a variant with six seeds gives two ensembles that share no member: their spread is
  a spread over training runs, as each seed row's is;
* nothing is trained: an ensemble costs its members' training, which the notes count.

Finished episodes are kept in ``build/`` as they end, so a killed run resumes; the records go to
``data/results/table_seed_ensembles.json`` at paper scale, and the table is drawn from them
(``make figures`` redraws it without an episode).

    figures/table_seed_ensembles.{md,csv,tex}
"""

from __future__ import annotations

from pathlib import Path
from types import ModuleType
from typing import Any, Callable, Mapping, Sequence

from paper_repro import paths
from paper_repro.config import is_smoke, scale
from paper_repro.experiments import generalisation_seeds as gs
from paper_repro.experiments import results
from paper_repro.experiments import seed_ensemble_episodes
from paper_repro.experiments import table_colours as tc
from paper_repro.experiments import table_generalisation as tg
from paper_repro.experiments import table_parts
from paper_repro.experiments.results_file import ResultsFile
from paper_repro.experiments.seed_ensemble_episodes import ENSEMBLE_SIZE, Ensemble, ensembles
from paper_repro.experiments.success_tables import cell
from paper_repro.report import seeds as stats
from paper_repro.report import tables

STEM = "table_seed_ensembles"
# Kept here, not in results.SCHEMAS (experiments/results_file.py says why).
RESULTS = "table_seed_ensembles.json"
SCHEMA = {"protocol": dict, "ensembles": dict, "policy_keys": dict, "records": list}
HEADER = ["Set / area", "Ensemble", "Target", "Members (%)", "Members at target", "Ensemble", "Ensemble at target"]
RESULTS_FILE = ResultsFile(RESULTS, SCHEMA, "table-seed-ensembles")


def read_results() -> dict[str, Any] | None:
    """The shipped records, validated; None when there are none yet."""
    return RESULTS_FILE.read()


def run(workers: int | None = None, episodes_per_area: int | None = None, layouts: int | None = None,
        fresh: bool = False) -> dict[str, Any]:
    """Evaluate every ensemble (those whose members are trained), write the table and, at paper scale, the records."""
    per_area, n_layouts = table_parts.protocol(workers, episodes_per_area, layouts)
    found = ensembles()
    if not found:
        raise SystemExit(f"{STEM}: no pipeline has {ENSEMBLE_SIZE} trained RLPD seeds: make train-hl-randomised "
                         "ARGS=\"--colours --seed K\" for K = 1, 2")
    return measure_and_write(found, STEM, RESULTS_FILE, write, per_area, n_layouts, workers, fresh)


def measure_and_write(found: Sequence[Ensemble], stem: str, results_file: ResultsFile,
                      write_tables: Callable[[Mapping[str, Any]], dict[str, Path]], per_area: int, layouts: int,
                      workers: int | None, fresh: bool, flight: ModuleType = seed_ensemble_episodes) -> dict[str, Any]:
    """``found`` flown (:func:`measured`, resumed from ``build/<stem>_checkpoint_<scale>.jsonl`` and the committed
    ``results_file`` unless ``fresh``), its table written and, at paper scale, its records."""
    raw = measured(found, per_area, layouts, workers, paths.build_dir() / f"{stem}_checkpoint_{scale()}.jsonl",
                   fresh, None if fresh else results_file.read(), flight)
    results_path = None if is_smoke() else results_file.write(raw)
    return {"table": write_tables(raw), "records": results_path, "raw": raw}


def measured(found: Sequence[Ensemble], per_area: int, layouts: int, workers: int | None, checkpoint: Path,
             fresh: bool, committed: Mapping[str, Any] | None,
             flight: ModuleType = seed_ensemble_episodes) -> dict[str, Any]:
    """The records of every ensemble of ``found`` on the episodes (``flight.measure``: ``seed_ensemble_episodes``'
    medoid, or another rule's module with the same ``measure`` and ``RULE``; resumed from ``checkpoint`` and
    ``committed``), with the ensembles' members and keys: a results file's content."""
    protocol, fingerprint, by_ensemble = flight.measure(found, per_area, layouts, workers, checkpoint,
                                                        fresh=fresh, committed=committed)
    return {"protocol": protocol, "fingerprint": fingerprint,
            "ensembles": {e.name: {"variant": e.variant, "seeds": list(e.seeds),
                                   "members": [paths.portable(f) for f in e.folders],
                                   "member_keys": [tg.policy_key(f) for f in e.folders]} for e in found},
            "policy_keys": {e.name: seed_ensemble_episodes.ensemble_key(e, flight.RULE) for e in found},
            "records": [{**r, "policy": name} for name, recs in by_ensemble.items() for r in recs]}


def ensembles_of(raw: Mapping[str, Any]) -> list[Ensemble]:
    """A results file's ensembles (their folders as recorded)."""
    return [Ensemble(e["variant"], tuple(e["seeds"]), tuple(Path(m) for m in e["members"]))
            for e in raw["ensembles"].values()]


def members_of(raw: Mapping[str, Any]) -> dict[str, list[dict] | None]:
    """Each ensemble member's own records in table-colours' results file, by its row name there (None: not
    in it, made under another protocol, so not on the ensembles' episodes, or of other weights)."""
    return members_in(raw, results.read(results.TABLE_COLOURS))


def same_protocol(source: Mapping[str, Any] | None, raw: Mapping[str, Any]) -> bool:
    """Whether ``source``, another table's results file, was flown on ``raw``'s episodes (per area, layouts)."""
    return source is not None and all(source["protocol"].get(k) == raw["protocol"].get(k)
                                      for k in ("episodes_per_area", "layouts"))


def members_in(raw: Mapping[str, Any], source: Mapping[str, Any] | None) -> dict[str, list[dict] | None]:
    """Each ensemble member's own records of sets (a)-(c) in ``source``, the results file of the table that flies
    the seeds one by one, by row name (None: not in it, made under another protocol, or of other weights)."""
    same = same_protocol(source, raw)
    by_policy = tc.by_policy_of(source) if same else {}
    keys = source.get("policy_keys", {}) if same else {}
    out: dict[str, list[dict] | None] = {}
    for entry in raw["ensembles"].values():
        names = Ensemble(entry["variant"], tuple(entry["seeds"]), ()).member_names()
        for name, key in zip(names, entry["member_keys"]):
            records = by_policy.get(name) if keys.get(name) == key else None
            out[name] = None if records is None else [r for r in records if r["set"] in tc.SETS]  # not the diagnostic's
    return out


def _rate(records: Sequence[Mapping[str, Any]]) -> tuple[int, int]:
    return sum(bool(r["success"]) for r in records), len(records)


# generalisation_seeds' row selection, used as it is: making it public there would change a file of
# table-colours' import closure and void that table's records (table_generalisation.code_key).
_records_of = gs._records_of


def rows(by_ensemble: Mapping[str, Sequence[dict]], found: Sequence[Ensemble],
         members: Mapping[str, Sequence[dict] | None]) -> list[list[Any]]:
    """Per row of issue 16's targets and per ensemble: its members' per-seed success (%) from ``members``
    (the table that flies them one by one) and the ensemble's own; then the targets each met, members per
    seed and ensemble."""
    layout = tc.seeds_layout()
    met: dict[str, tuple[list[list[bool]], list[bool]]] = {}
    out = []
    for key in gs.keys(layout):
        target = gs.target_of(key, layout)
        label = f"(a) {gs.SEEN_GROUP}" if key == gs.SEEN_GROUP else layout.label(key)
        for ensemble in found:
            name = ensemble.name
            own = _records_of(key, layout.group(by_ensemble.get(name, [])), layout)
            if not own:
                continue
            theirs = [_records_of(key, layout.group(members[m]), layout) if members.get(m) else []
                      for m in ensemble.member_names()]
            rates = [s / n if n else None for s, n in map(_rate, theirs)]
            successes, episodes_ = _rate(own)
            hit = None if target is None else successes / episodes_ >= target - 1e-12
            member_hits = None if target is None else [None if r is None else r >= target - 1e-12 for r in rates]
            if member_hits is not None:
                seeds_met, ensemble_met = met.setdefault(name, ([[] for _ in rates], []))
                for seed_hits, h in zip(seeds_met, member_hits):
                    seed_hits.append(h)
                ensemble_met.append(hit)
            counted = member_hits is not None and None not in member_hits  # every member has records here
            out.append([label, name, None if target is None else f">= {100 * target:.3g} %",
                        stats.format_values([None if r is None else 100 * r for r in rates]),
                        f"{sum(member_hits)} of {len(member_hits)}" if counted else None,
                        cell(successes, episodes_), None if hit is None else ("yes" if hit else "no")])
    for name, (seeds_met, ensemble_met) in met.items():
        known = all(None not in h for h in seeds_met)  # every member has records on every target row
        out.append([gs.EVERY_TARGET, name, f"all {len(ensemble_met)}",
                    stats.format_values([100 * sum(h) / len(h) if None not in h else None for h in seeds_met]),
                    f"{sum(all(h) for h in seeds_met)} of {len(seeds_met)}" if known else None,
                    f"{sum(ensemble_met)} of {len(ensemble_met)} ({100 * sum(ensemble_met) / len(ensemble_met):.3g} %)",
                    "yes" if all(ensemble_met) else "no"])
    return out


def flown_shares(records: Sequence[Mapping[str, Any]]) -> list[float]:
    """The share of an ensemble's HL steps on which each member's subgoal flew, over its records."""
    totals = [sum(r["flown"][i] for r in records) for i in range(len(records[0]["flown"]))] if records else []
    steps = sum(totals)
    return [t / steps for t in totals] if steps else []


def notes(raw: Mapping[str, Any], source: str = "table-colours") -> list[str]:
    """The table's notes; ``source``: the command whose records hold the members' own flights."""
    protocol = raw["protocol"]
    by_ensemble = records_by_ensemble(raw)
    shares = "; ".join(f"{name}: " + ", ".join(f"{100 * s:.0f} %" for s in flown_shares(recs))
                       for name, recs in by_ensemble.items())
    members = "; ".join(f"{name} = {', '.join(e['members'])}" for name, e in raw["ensembles"].items())
    return [
        f"Each ensemble: {protocol['size']} RLPD seeds of one {source} pipeline (same demos, trunk and budget), "
        f"flown as one policy: at each HL step every member proposes its subgoal and the {protocol['rule']} flies "
        "(agents/high_level/seed_ensemble.py); the seeds in disjoint groups in seed order, so ensembles of one "
        f"pipeline share no member. Members: {members}. Nothing is trained for an ensemble: it costs its members' "
        "RLPD runs.",
        f"Episodes: table-colours' sets (a)-(c), {protocol['episodes_per_area']} episode(s) per area of the paper's "
        f"scene and {protocol['layouts']} held-out layouts per set, the same reset seeds and layouts. Members (%): "
        f"each member's own success there, in seed order, from data/results/{source.replace('-', '_')}.json (a dash: "
        f"not in it; make {source}). Ensemble: successes / episodes, 95 % Wilson interval.",
        "Target: issue 16's for a randomised policy (>= 59/60 seen, >= 18/20 on every unseen and occluded area of "
        "the paper's scene, >= 85 % on (b), >= 75 % on (c)); the last rows: the targets each member and the ensemble "
        f"meet. HL steps flown per member, in seed order: {shares or 'none'}.",
    ]


def records_by_ensemble(raw: Mapping[str, Any]) -> dict[str, list[dict]]:
    out: dict[str, list[dict]] = {name: [] for name in raw["ensembles"]}
    for record in raw["records"]:
        out.setdefault(record["policy"], []).append(record)
    return out


def rows_from(raw: Mapping[str, Any]) -> list[list[Any]]:
    """The table's rows from a results file's records and the members' in table-colours'."""
    return rows(records_by_ensemble(raw), ensembles_of(raw), members_of(raw))


def write(raw: Mapping[str, Any]) -> dict[str, Path]:
    """The table from the ensembles' records and their members' (table-colours')."""
    table_rows = rows_from(raw)
    print(tables.to_markdown(HEADER, table_rows))
    return tables.write_table(STEM, HEADER, table_rows, notes=notes(raw),
                              caption="Seed ensembles: a pipeline's RLPD seeds flown together, on issue 16's targets")


def from_results() -> dict[str, Path] | str:
    """The table from the shipped records, or why not."""
    raw = read_results()
    if raw is None:
        return f"skipped: no data/results/{RESULTS} (run make table-seed-ensembles)"
    return write(raw)

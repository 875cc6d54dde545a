"""The generalisation benchmark (issue 16): its protocol, rows, curve and a real smoke run."""

from __future__ import annotations

import numpy as np
import pytest

from paper_repro import scenario as sc
from paper_repro.experiments import table_generalisation as tg


def test_protocol_uses_held_out_layouts_and_every_area():
    specs = tg.episodes(2, 3)
    assert [e.goal_area for e in specs["paper_scene"]][::2] == list(tg.PAPER_SCENE_AREAS)
    assert {"behind_cube_occluded", "behind_cylinder_occluded"} <= set(tg.PAPER_SCENE_AREAS)
    assert list(tg.LAYOUT_SETS) == ["held_out", "held_out_capsule", "held_out_dense"]
    for name in tg.LAYOUT_SETS:
        assert [e.layout_seed for e in specs[name]] == [sc.HELD_OUT_LAYOUT_SEED + k for k in range(3)]
        assert [e.goal_area for e in specs[name]] == ["behind_first", "behind_second", "behind_first"]
    seeds = [e.seed for group in specs.values() for e in group]
    assert len(set(seeds)) == len(seeds)  # no two episodes share a reset seed


def _record(set_, area, success, collision=False, ratio=None):
    return {"set": set_, "goal_area": area, "success": success, "collision": collision, "length_over_rrt": ratio}


def test_rows_and_not_trained():
    records = [_record("paper_scene", "behind_cube_occluded", True, ratio=1.2),
               _record("paper_scene", "behind_cube_occluded", False, True),
               _record("held_out", "behind_first", True, ratio=1.1), _record("held_out", "behind_second", True, ratio=1.3)]
    rows = tg.rows({"paper": records, "randomised": None})
    occluded = [r for r in rows if r[0] == "(a) behind_cube_occluded (occluded)"]
    assert occluded[0][1:] == ["paper", "1/2 (9-91 %)", 1, 1.2, None]  # no course recorded
    assert occluded[1][1:] == ["randomised", tg.NOT_TRAINED, None, None, None]
    records[2]["course_error_deg"], records[3]["course_error_deg"] = 2.0, 5.0
    assert [r for r in tg.rows({"paper": records}) if r[0] == "(b) held-out layouts"][0][5] == 3.5
    held = [r for r in rows if r[0] == "(b) held-out layouts"]
    assert held[0][2].startswith("2/2") and held[0][4] == pytest.approx(1.2)
    assert not [r for r in rows if r[0].startswith("(a) near_cube") and r[1] == "paper"]  # no records, no row


def test_course_error_compares_each_steps_flight_with_its_subgoal():
    yaw = np.radians(30.0)
    frame = np.array([0.0, 0.0, 2.0, 0.0, 0.0, yaw])
    ahead = np.array([1.9, 0.0, 0.0, 0.0])
    along = np.array([np.cos(yaw), np.sin(yaw)])
    # two steps straight along the subgoal's direction (the frame's heading): no error
    steps = [(frame, np.zeros(2), ahead), (frame, 0.4 * along, ahead)]
    assert tg.course_error_deg(steps, 0.8 * along) == pytest.approx(0.0, abs=1e-9)
    # the second step flies 10 deg left of its subgoal: mean 5 deg
    left = np.array([np.cos(yaw + np.radians(10.0)), np.sin(yaw + np.radians(10.0))])
    assert tg.course_error_deg(steps, 0.4 * along + 0.4 * left) == pytest.approx(5.0)
    # a sideways subgoal (dy) is measured in the frame's heading: flying 90 deg left of the heading is on it
    sideways = [(frame, np.zeros(2), np.array([0.0, 1.0, 0.0, 0.0]))]
    assert tg.course_error_deg(sideways, 0.4 * np.array([-np.sin(yaw), np.cos(yaw)])) == pytest.approx(0.0, abs=1e-9)
    assert tg.course_error_deg(sideways, 0.4 * along) == pytest.approx(90.0)
    # a subgoal too short to have a direction, or a step that hardly moved, is left out
    assert tg.course_error_deg([(frame, np.zeros(2), np.array([0.3, 0.2, 0.0, 0.0]))], 0.4 * left) is None
    assert tg.course_error_deg([(frame, np.zeros(2), ahead)], 0.05 * left) is None


def test_curve_points_and_image():
    curve = {16: [_record("held_out", "behind_first", True), _record("held_out", "behind_first", False)],
             1: [_record("held_out", "behind_first", False)], 0: [_record("held_out", "behind_first", True)]}
    points = tg.curve_points(curve)
    assert [p["layouts"] for p in points] == [1, 16, 0]
    assert [p["rate"] for p in points] == [0.0, 0.5, 1.0]
    assert points[-1]["x"] == tg.UNLIMITED_X and points[0]["low"] == 0.0
    image = tg.curve_image({"held_out": points})
    assert image.ndim == 3 and image.std() > 0
    assert tg.curve_image({"held_out": []}).shape == image.shape
    dense = {16: [_record("held_out_dense", "behind_first", False)], 0: [_record("held_out_dense", "behind_first", True)]}
    dense_points = tg.curve_points({**curve, **{n: curve[n] + dense.get(n, []) for n in curve}}, "held_out_dense")
    assert [(p["layouts"], p["rate"]) for p in dense_points] == [(16, 0.0), (0, 1.0)]  # only that set's records
    both = tg.curve_image({"held_out": points, "held_out_dense": dense_points})
    assert both.shape == image.shape and not np.array_equal(both, image)  # the second series is drawn


def test_smoke_run_writes_the_table_and_the_curve(monkeypatch):
    monkeypatch.setattr(tg, "PAPER_SCENE_AREAS", ("behind_cylinder_occluded",))
    # The paper's policy and every variant's seed 0 fly, with the randomised one's seed 1 where shipped
    # (a seed row, and the table over seeds), and one curve policy; every shipped policy is loaded at the end.
    every = tg.policy_dirs()
    flown = {name: folder for name, folder in every.items()
             if tg.SEED_MARK not in name or name == tg.seed_label("randomised", 1)}
    curve = {n: folder for n, folder in tg.curve_dirs().items() if n in (0, 1)}
    monkeypatch.setattr(tg, "policy_dirs", lambda: flown)
    monkeypatch.setattr(tg, "curve_dirs", lambda: curve)
    out = tg.run(workers=1, episodes_per_area=1, layouts=1)
    text = out["table"]["md"].read_text()
    assert "(a) behind_cylinder_occluded (occluded)" in text and "(c) held-out layouts + capsule" in text
    assert "(d) held-out dense layouts" in text
    records = out["raw"]["records"]
    assert out["records"] is None  # smoke scale: no results file
    if out["raw"]["policies"]["paper"] is not None:
        paper = [r for r in records if r["policy"] == "paper"]
        assert [r["set"] for r in paper] == ["paper_scene", "held_out", "held_out_capsule", "held_out_dense"]
        capsule = [r for r in paper if r["set"] == "held_out_capsule"][0]
        assert capsule["scene"] == sc.random_layout(sc.HELD_OUT_LAYOUT_SEED, capsule=True).name
        dense = [r for r in paper if r["set"] == "held_out_dense"][0]
        assert dense["scene"] == sc.random_layout(sc.HELD_OUT_LAYOUT_SEED, dense=True).name
        for r in paper:
            assert r["rrt_length"] is None or r["rrt_length"] > 0
            if r["success"] and r["rrt_length"]:
                assert r["length_over_rrt"] == pytest.approx(r["path_length"] / r["rrt_length"])
            assert r["course_error_deg"] is None or 0.0 <= r["course_error_deg"] <= 180.0
    assert out["figure"].exists()
    from paper_repro.agents.high_level.policy import load_policy

    for name, folder in flown.items():  # each policy's own subgoal frame, named in the notes
        if folder is not None:
            frame = load_policy(folder).subgoal_reference
            assert out["raw"]["frames"][name] == frame and f"{name} {frame}" in text
    if flown.get(tg.seed_label("randomised", 1)) is not None and flown["randomised"] is not None:
        assert out["seeds_table"] is not None and "randomised" in out["seeds_table"]["md"].read_text()
    for name, folder in every.items():  # every shipped policy loads, in the frame its header names
        if folder is not None:
            assert load_policy(folder).subgoal_reference == tg.policy_frame(folder), name
    with pytest.raises(ValueError, match=r"layouts = 0 is not allowed: use a positive integer"):
        tg.run(workers=1, episodes_per_area=1, layouts=0)


def test_bad_workers():
    with pytest.raises(ValueError, match=r"workers = 0 is not allowed"):
        tg.run(workers=0)


# A smoke benchmark whose episodes are stand-ins (a record made from the spec, no env) that kills
# itself with SIGKILL when the ``nth`` episode starts: what is checkpointed must survive it.
KILLED_RUN = """
import os, signal, sys
from paper_repro.experiments import table_generalisation as tg

calls = []
KILL_AT = 0  # the episode (1-based) that kills the run; 0: none


class NoWorker:
    def __init__(self, policy, scenario):
        pass


def stand_in(worker, spec):
    calls.append(spec)
    if len(calls) == KILL_AT:
        os.kill(os.getpid(), signal.SIGKILL)
    return {**tg.dataclasses.asdict(spec), "success": spec.seed % 3 != 0, "collision": False, "path_length": 1.5,
            "rrt_length": 1.0, "length_over_rrt": 1.5, "scene": "stand-in", "steps": 1,
            "path": [[0.0, 0.0, 2.0], [1.5, 0.0, 2.0]]}


if __name__ == "__main__":
    KILL_AT = int(sys.argv[1])
    tg.Worker, tg.run_one = NoWorker, stand_in
    tg.run(workers=1, episodes_per_area=1, layouts=2)
"""


def test_a_killed_benchmark_resumes_from_its_checkpoint_and_gives_the_same_records(tmp_path, monkeypatch):
    import json
    import os
    import subprocess
    import sys

    from paper_repro import paths

    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    script = tmp_path / "killed_benchmark.py"
    script.write_text(KILLED_RUN)
    killed = subprocess.run([sys.executable, str(script), "4"], capture_output=True, text=True, env=dict(os.environ),
                            timeout=600)
    assert killed.returncode == -9, killed.stdout + killed.stderr
    store = tg.Checkpoint(tg.protocol_of(1, 2), code=tg.code_key())
    assert [len(done) for done in store.records.values()] == [3]  # three episodes finished before the kill

    namespace: dict = {}
    exec(compile(KILLED_RUN.replace('if __name__ == "__main__":', "if False:"), "stand_in", "exec"), namespace)
    monkeypatch.setattr(tg, "Worker", namespace["NoWorker"])
    monkeypatch.setattr(tg, "run_one", namespace["stand_in"])
    resumed = tg.run(workers=1, episodes_per_area=1, layouts=2)
    # every episode of every shipped policy: the table's (all sets) and the curve's others (held-out only)
    table_policies = [p for p in resumed["raw"]["policies"].values() if p]
    every = (len(table_policies) * (len(tg.PAPER_SCENE_AREAS) + 2 * len(tg.LAYOUT_SETS))
             + 2 * len(tg.CURVE_SETS) * len(set(tg.curve_dirs()) - {0}))
    assert len(namespace["calls"]) == every - 3  # only the episodes the kill left undone

    namespace["calls"].clear()
    again = tg.run(workers=1, episodes_per_area=1, layouts=2)  # the checkpoint stays: nothing to evaluate
    assert namespace["calls"] == []
    assert json.dumps(again["raw"]["records"]) == json.dumps(resumed["raw"]["records"])

    # a fresh clone: no build/, the committed results file (monkeypatched: smoke writes none) holds them all
    store.path.unlink()
    monkeypatch.setattr(tg.results, "read", lambda name: json.loads(json.dumps(again["raw"])))
    cloned = tg.run(workers=1, episodes_per_area=1, layouts=2)
    assert namespace["calls"] == []
    assert json.dumps(cloned["raw"]["records"]) == json.dumps(resumed["raw"]["records"])
    assert cloned["raw"]["curve_records"] == again["raw"]["curve_records"] != []
    other_protocol = {**again["raw"], "fingerprint": "another protocol's or code's"}
    monkeypatch.setattr(tg.results, "read", lambda name: other_protocol)
    store.path.unlink()
    tg.run(workers=1, episodes_per_area=1, layouts=2)
    assert len(namespace["calls"]) == every  # not its records: every episode again

    namespace["calls"].clear()
    fresh = tg.run(workers=1, episodes_per_area=1, layouts=2, fresh=True)
    assert len(namespace["calls"]) == every
    assert json.dumps(resumed["raw"]["records"]) == json.dumps(fresh["raw"]["records"])
    assert resumed["table"]["md"].read_text() == fresh["table"]["md"].read_text()


def test_a_checkpoint_skips_a_cut_line_and_is_not_resumed_by_another_protocol(tmp_path):
    path = tmp_path / "checkpoint.jsonl"
    first = tg.Checkpoint({"layouts": 2}, path)
    first.add("abc", "held_out/behind_first/0", {"success": True})
    with open(path, "a") as handle:
        handle.write('{"policy": "abc", "episode": "held_out/behind_second/1", "rec')  # a kill mid-write
    resumed = tg.Checkpoint({"layouts": 2}, path)
    assert resumed.records == {"abc": {"held_out/behind_first/0": {"success": True}}}
    resumed.add("abc", "held_out/behind_second/1", {"success": False})  # after the cut line, not glued to it
    assert len(tg.Checkpoint({"layouts": 2}, path).records["abc"]) == 2
    assert tg.Checkpoint({"layouts": 3}, path).records == {}
    assert tg.Checkpoint({"layouts": 2}, path).records == {}  # the other protocol started it over
    tg.Checkpoint({"layouts": 2}, path, code="a").add("abc", "held_out/behind_first/0", {"success": True})
    assert len(tg.Checkpoint({"layouts": 2}, path, code="a").records["abc"]) == 1
    assert tg.Checkpoint({"layouts": 2}, path, code="a", fresh=True).records == {}  # --fresh: started over
    tg.Checkpoint({"layouts": 2}, path, code="a").add("abc", "held_out/behind_first/0", {"success": True})
    assert tg.Checkpoint({"layouts": 2}, path, code="b").records == {}  # other code: not reused


def test_the_code_key_follows_the_sources_an_episode_imports_and_the_ll(tmp_path, monkeypatch):
    import shutil

    from paper_repro import paths
    from paper_repro.control import learned

    key = tg.code_key()
    assert key == tg.code_key() and len(key) == 16
    package = tmp_path / "paper_repro"
    shutil.copytree(paths.PACKAGE_DIR, package, ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.setattr(paths, "PACKAGE_DIR", package)
    monkeypatch.setattr(learned, "shipped_checkpoint_dir", lambda dynamics=None: tmp_path / "no_ll")
    first = tg.code_key()
    for unrelated in ("experiments/readme_results.py", "cli.py", "experiments/sweep_report.py"):
        with open(package / unrelated, "a") as handle:
            handle.write("\n# an edit no episode can see\n")
        assert tg.code_key() == first, unrelated  # records survive it
    for source in ("sim/sonar.py", "envs/high_level.py", "experiments/table_generalisation.py"):
        before = tg.code_key()
        with open(package / source, "a") as handle:
            handle.write("\nEDITED = True\n")
        assert tg.code_key() != before, source  # an edited source an episode runs
    from paper_repro import info

    before, numerics = tg.code_key(), info.numerics()
    monkeypatch.setattr(info, "numerics", lambda: {**numerics, "vector_flags": ["sse2"]})
    assert tg.code_key() != before  # another machine's vector code: its records are not these
    ll = tmp_path / "ll"
    ll.mkdir()
    (ll / "policy.npz").write_bytes(b"weights")
    monkeypatch.setattr(learned, "shipped_checkpoint_dir", lambda dynamics=None: ll)
    with_ll = tg.code_key()
    (ll / "policy.npz").write_bytes(b"retrained weights")
    assert tg.code_key() != with_ll  # a retrained LL


def test_other_rlpd_seeds_are_rows_of_their_own_after_their_policy(monkeypatch, tmp_path):
    from paper_repro.experiments import randomised_hl

    made = {}
    for layouts_plus, seed in (((0, False), 2), ((0, True), 1)):
        folder = tmp_path / randomised_hl.shipped_name(*layouts_plus, seed=seed)
        folder.mkdir()
        (folder / "policy.npz").write_bytes(b"weights")
        made[(layouts_plus[1], seed)] = folder
    (tmp_path / randomised_hl.shipped_name(0, seed=3)).mkdir()  # no policy.npz: not trained, no row
    monkeypatch.setattr(randomised_hl, "shipped_dir",
                        lambda layouts, plus_training=False, seed=0, boxes=False, capsule=False, colours=False,
                        recoloured_training=False, gaps=False: tmp_path / randomised_hl.shipped_name(
                            layouts, plus_training, seed, boxes, capsule, colours, recoloured_training, gaps))
    (tmp_path / randomised_hl.shipped_name(0)).mkdir()
    (tmp_path / randomised_hl.shipped_name(0) / "policy.npz").write_bytes(b"seed 0")
    dirs = tg.policy_dirs()
    assert list(dirs)[1:] == ["randomised", "randomised, seed 2", tg.PLUS_TRAINING, f"{tg.PLUS_TRAINING}, seed 1",
                              tg.BOXES, tg.CAPSULES]
    assert dirs["randomised, seed 2"] == made[(False, 2)] and dirs[f"{tg.PLUS_TRAINING}, seed 1"] == made[(True, 1)]
    assert dirs[tg.PLUS_TRAINING] is None  # its seed 0 is not trained here: a 'not trained' row
    records = [_record("held_out", "behind_first", True, ratio=1.0)]
    rows = tg.rows({name: (None if folder is None else records) for name, folder in dirs.items()})
    held = [r[1] for r in rows if r[0] == "(b) held-out layouts"]
    assert held[1:] == ["randomised", "randomised, seed 2", tg.PLUS_TRAINING, f"{tg.PLUS_TRAINING}, seed 1",
                        tg.BOXES, tg.CAPSULES]


def test_the_cylinder_figure_draws_each_policys_runs_behind_the_cylinder(tmp_path, monkeypatch):
    """One panel per policy with episodes behind the cylinder: its paths in the outcome's colour,
    from the records alone; a policy without such episodes gets none, and no episode at all none."""
    from paper_repro import paths
    from paper_repro.experiments import figure_generalisation_paths as fig, figures

    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))

    def flown(policy, area, success, end):
        path = np.linspace([0.0, 0.0, 2.0], end, 41)  # 8 HL steps at 10 Hz
        return {"policy": policy, "set": "paper_scene", "goal_area": area, "success": success, "steps": 8,
                "path": path.tolist()}

    raw = {"policies": {"paper": "a", "randomised": "b", "randomised + paper scene": None},
           "records": [flown("paper", "behind_cylinder", True, [10.0, -9.0, 2.0]),
                       flown("paper", "behind_cylinder_occluded", False, [9.0, -4.5, 2.6]),
                       flown("randomised", "near_cube", True, [9.5, 3.8, 2.0])]}
    one = fig.image(raw)
    raw["policies"]["randomised"] = raw["policies"]["paper"]
    raw["records"].append(flown("randomised", "behind_cylinder", True, [10.0, -9.0, 2.0]))
    two = fig.image(raw)
    assert two.shape[1] > one.shape[1] and two.shape[0] == one.shape[0]  # a second panel beside the first
    for colour in (fig.SUCCESS, fig.FAILURE):
        assert np.any(np.all(one == colour, axis=-1))
    assert fig.image({"policies": raw["policies"], "records": raw["records"][2:3]}) is None
    saved = tg.save_cylinder_paths(raw)
    assert saved.name == fig.FIGURE_NAME and saved.is_relative_to(tmp_path)
    message = figures.figure_functions()["generalisation_cylinder"]()
    assert not isinstance(message, str) or message.startswith("skipped")


def test_preview_measures_only_the_named_policies_and_refuses_unknown_ones(monkeypatch):
    monkeypatch.setattr(tg, "PAPER_SCENE_AREAS", ("near_cube",))
    monkeypatch.setattr(tg, "LAYOUT_SETS", {"held_out": tg.LAYOUT_SETS["held_out"]})
    chosen = tg.preview(("paper",), episodes_per_area=1, layouts=1)
    assert [(row[0], row[1]) for row in chosen] == [("(a) near_cube (seen)", "paper"), ("(b) held-out layouts", "paper")]
    with pytest.raises(ValueError, match=r"policies \['nope'\] are not the table's; allowed: 'paper'"):
        tg.preview(("nope",))
    with pytest.raises(ValueError, match=r"episodes_per_area = 0 is not allowed"):
        tg.preview(("paper",), episodes_per_area=0)


def test_the_shipped_records_regroup_into_the_tables_rows_and_curves():
    raw = {"records": [{"policy": "b", "n": 1}, {"policy": "a", "n": 2}, {"policy": "b", "n": 3}],
           "curve": [{"layouts": 1}], "curve_dense": None}
    from paper_repro.experiments import generalisation_seeds

    assert generalisation_seeds.records_by_policy(raw) == {"b": [{"policy": "b", "n": 1}, {"policy": "b", "n": 3}],
                                                           "a": [{"policy": "a", "n": 2}]}
    assert tg.curves_of(raw) == {"held_out": [{"layouts": 1}], "held_out_dense": []}

"""Notebooks follow the kit's convention (numbered, committed without outputs) and read as a tutorial:
each opens with its paper section's equations linked to the code, has a "try it" cell and closes
with the paper's numbers beside ours; their README is generated and current."""

from __future__ import annotations

import importlib
import inspect
import json
import re
from pathlib import Path

import nbformat
import pytest

from paper_repro import notebooks, paths, targets
from paper_repro.experiments import PAPER_ITEMS, paper_item, paper_vs_ours

NOTEBOOKS = notebooks.notebook_paths()


def test_the_quickstart_notebook_exists():
    assert "00_quickstart.ipynb" in [path.name for path in NOTEBOOKS]


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.name)
def test_notebook_is_named_and_committed_without_outputs(path):
    assert notebooks.NAME_PATTERN.match(path.name), f"{path.name}: name it NN_topic.ipynb"
    notebook = nbformat.read(path, as_version=4)
    nbformat.validate(notebook)
    problems = notebooks.output_problems(notebook)
    assert not problems, f"{path.name}: {problems}; run `python -m paper_repro strip-notebooks`"


def test_strip_outputs_removes_what_must_not_be_committed():
    notebook = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_code_cell("print(1)", execution_count=3, metadata={"execution": {}},
                                  outputs=[nbformat.v4.new_output("stream", text="1\n")]),
        nbformat.v4.new_markdown_cell("text"),
    ], metadata={"widgets": {"state": {}}})
    assert len(notebooks.output_problems(notebook)) == 3
    assert notebooks.strip_outputs(notebook)
    assert notebooks.output_problems(notebook) == []
    assert "execution" not in notebook.cells[0].metadata
    assert not notebooks.strip_outputs(notebook)


# ---------------------------------------------------------------- the tutorial's shape (issue 19)

LINK = re.compile(r"\[`(paper_repro(?:\.\w+)+)`\]\((\.\./paper_repro/[\w/]+\.py)\)")


def _cells(path):
    return nbformat.read(path, as_version=4).cells


def _resolve(dotted: str):
    """The module and object a dotted name means: the longest importable prefix, then attributes."""
    parts = dotted.split(".")
    for split in range(len(parts), 0, -1):
        try:
            module = importlib.import_module(".".join(parts[:split]))
        except ModuleNotFoundError:
            continue
        target = module
        for name in parts[split:]:
            target = getattr(target, name)  # AttributeError: the link names nothing
        return module, target
    raise ImportError(dotted)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.name)
def test_notebook_opens_with_its_paper_section_and_equations_linked_to_code(path):
    opening = _cells(path)[0]
    assert opening.cell_type == "markdown" and opening.source.startswith(f"# {path.stem[:2]} ")
    assert "**Paper section:**" in opening.source, f"{path.name}: name the paper section it reproduces"
    assert "$$" in opening.source, f"{path.name}: write the section's equations in LaTeX"
    assert LINK.search(opening.source), f"{path.name}: link each equation to the function implementing it"


def test_every_equation_link_names_a_function_in_the_linked_file():
    links = [(path.name, m) for path in NOTEBOOKS for cell in _cells(path) if cell.cell_type == "markdown"
             for m in LINK.finditer(cell.source)]
    assert len(links) >= 2 * len(NOTEBOOKS)
    for name, match in links:
        dotted, target = match.groups()
        module, obj = _resolve(dotted)
        assert callable(obj) or isinstance(obj, property), f"{name}: {dotted} is not a function, class or property"
        linked = (paths.notebooks_dir() / target).resolve()
        assert linked == Path(inspect.getsourcefile(module)).resolve(), f"{name}: {dotted} is not in {target}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.name)
def test_notebook_has_a_try_it_cell_and_closes_with_its_own_claims(path):
    cells = _cells(path)
    tries = [i for i, cell in enumerate(cells) if cell.cell_type == "markdown" and cell.source.startswith("## Try it")]
    assert tries and cells[tries[0] + 1].cell_type == "code", f"{path.name}: a '## Try it' cell, then its code"
    last = [cell for cell in cells if cell.cell_type == "code"][-1]
    assert f'paper_vs_ours.closing_markdown("{path.stem}")' in last.source, f"{path.name}: close with its claims"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda path: path.name)
def test_notebook_links_the_paper_index_from_its_first_cell(path):
    first = _cells(path)[0]
    assert first.cell_type == "markdown"
    assert "](../paper_repro/experiments/__init__.py)" in first.source, f"{path.name}: link experiments.PAPER_ITEMS"
    assert "](README.md#where-each-paper-table-and-figure-is-made)" in first.source
    assert "### Where each paper table and figure is made" in notebooks.readme_block(timings={})


def test_every_notebook_has_closing_claims_and_the_paper_index_points_at_real_code():
    assert set(paper_vs_ours.CLAIMS) == {path.stem for path in NOTEBOOKS}
    for item in PAPER_ITEMS:
        assert callable(targets.resolve(item.function)), item.function
        assert (paths.notebooks_dir() / f"{item.notebook}.ipynb").exists(), item.notebook
        assert paper_item(item.label) is item
    with pytest.raises(KeyError, match="known:"):
        paper_item("fig:nope")


def test_the_readme_lists_every_notebook_and_is_up_to_date():
    readme = (paths.notebooks_dir() / "README.md").read_text()
    assert notebooks.readme_block() in readme, "run `make notebooks` (or notebooks.update_readme()) to refresh it"
    for path in NOTEBOOKS:
        assert f"[`{path.name}`]({path.name})" in readme
    for item in PAPER_ITEMS:
        assert f"`{item.label}`" in readme


def test_timings_are_merged_per_scale_and_unmeasured_ones_say_so(tmp_path):
    timings = tmp_path / "timings.json"
    notebooks.record_timings("smoke", {"00_quickstart": 3.21}, timings)
    notebooks.record_timings("paper", {"00_quickstart": 250.0}, timings)
    notebooks.record_timings("smoke", {"01_simulator": 9.0}, timings)
    data = notebooks.read_timings(timings)
    assert data["smoke"]["00_quickstart"]["seconds"] == 3.2 and data["smoke"]["01_simulator"]["seconds"] == 9.0
    block = notebooks.readme_block(data)
    assert "| 3 s (" in block and "| 4 min (" in block and "not measured yet" in block
    timings.write_text("{not json")
    with pytest.raises(SystemExit, match="not valid JSON"):
        notebooks.read_timings(timings)


def test_update_readme_rewrites_only_the_generated_part(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# Notebooks\n\nhand-written\n")
    notebooks.update_readme(readme, timings={})
    once = readme.read_text()
    assert once.startswith("# Notebooks\n\nhand-written\n") and notebooks.README_BEGIN in once
    notebooks.update_readme(readme, timings={})
    assert readme.read_text() == once


def test_closing_claims_read_ours_from_the_results_files(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    results_dir = tmp_path / "data" / "results"
    results_dir.mkdir(parents=True)
    summary = {"episodes": 20, "successes": 7}
    (results_dir / "ll_eval.json").write_text(json.dumps({"protocol": {}, "summary": summary, "records": []}))
    (claim,) = paper_vs_ours.claims("02_low_level_sac_her")
    assert (claim.paper, claim.ours, claim.command) == ("20/20", "7/20", "make table-ll")
    (results_dir / "ll_eval.json").write_text("{truncated")
    with pytest.raises(Exception, match="ll_eval.json"):
        paper_vs_ours.claims("02_low_level_sac_her")

"""Notebooks follow the kit's convention: numbered, committed without outputs."""

from __future__ import annotations

import nbformat
import pytest

from paper_repro import notebooks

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

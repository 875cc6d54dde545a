"""The kit's notebooks: list them, keep them free of outputs, execute them outside git.

Convention (notebooks/README.md): ``notebooks/NN_name.ipynb``, one per paper section, thin
(they call the package), committed without outputs, executed by ``make test`` at smoke scale,
with a cell that asserts what matters. Executed copies go to ``build/notebooks/``, never back
into ``notebooks/``. The Jupyter packages come with the ``dev`` extra and are imported lazily.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path
from typing import Any, Sequence

from paper_repro import config, paths

NAME_PATTERN = re.compile(r"^\d\d_[a-z0-9_]+\.ipynb$")


def notebook_paths() -> list[Path]:
    """Every notebook in ``notebooks/``, in numbered order."""
    return sorted(paths.notebooks_dir().glob("*.ipynb"))


def output_problems(notebook: dict[str, Any]) -> list[str]:
    """What a committed notebook must not carry: outputs, execution counts, widget state."""
    problems = []
    for index, cell in enumerate(notebook.get("cells", [])):
        if cell.get("outputs"):
            problems.append(f"cell {index} has outputs")
        if cell.get("execution_count") is not None:
            problems.append(f"cell {index} has an execution count")
    if "widgets" in notebook.get("metadata", {}):
        problems.append("notebook metadata has widget state")
    return problems


def strip_outputs(notebook: dict[str, Any]) -> bool:
    """Remove outputs, execution counts, timings and widget state in place; True if changed."""
    before = repr(notebook)
    for cell in notebook.get("cells", []):
        if cell.get("cell_type") == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
        cell.get("metadata", {}).pop("execution", None)
    notebook.get("metadata", {}).pop("widgets", None)
    return repr(notebook) != before


def strip_all(check: bool = False) -> None:
    """``strip-notebooks``: strip every notebook in place, or with ``check`` only report."""
    import nbformat

    dirty = []
    for path in notebook_paths():
        notebook = nbformat.read(path, as_version=4)
        if check:
            if output_problems(notebook):
                dirty.append(path.name)
        elif strip_outputs(notebook):
            nbformat.write(notebook, path)
            print(f"stripped {path.name}")
    if dirty:
        raise SystemExit(f"notebooks with outputs: {', '.join(dirty)}; "
                         "run `python -m paper_repro strip-notebooks`")


def _select(names: Sequence[str] | None) -> list[Path]:
    available = notebook_paths()
    if not names:
        return available
    by_name = {key: path for path in available for key in (path.name, path.stem)}
    unknown = [name for name in names if name not in by_name]
    if unknown:
        raise SystemExit(f"unknown notebook(s): {', '.join(unknown)}; "
                         f"known: {', '.join(path.stem for path in available)}")
    return [by_name[name] for name in names]


def _current_env_kernel_manager() -> type:
    """A KernelManager whose python kernel is this interpreter, as nbval's --nbval-current-env.

    The "python3" kernel spec that ipykernel installs runs whatever ``python`` is on PATH,
    which is not the venv's when make calls ``.venv/bin/python`` without activating it.
    """
    import ipykernel.kernelspec
    from jupyter_client import KernelManager
    from jupyter_client.kernelspec import KernelSpecManager

    class CurrentEnvKernelSpecs(KernelSpecManager):
        def get_kernel_spec(self, kernel_name: str) -> Any:
            return self.kernel_spec_class(resource_dir=ipykernel.kernelspec.RESOURCES,
                                          **ipykernel.kernelspec.get_kernel_dict())

    class CurrentEnvKernelManager(KernelManager):
        def __init__(self, **kwargs: Any) -> None:
            super().__init__(kernel_spec_manager=CurrentEnvKernelSpecs(), **kwargs)

    return CurrentEnvKernelManager


def execute(path: Path, timeout: int = 3600) -> Path:
    """Execute one notebook (cwd ``notebooks/``) into ``build/notebooks/`` (.ipynb + .html)."""
    import nbformat
    from nbclient import NotebookClient
    from nbconvert import HTMLExporter

    notebook = nbformat.read(path, as_version=4)
    client = NotebookClient(notebook, timeout=timeout, kernel_name="python3",
                            kernel_manager_class=_current_env_kernel_manager(),
                            resources={"metadata": {"path": str(path.parent)}})
    target = paths.notebook_outputs_dir() / path.name
    try:
        client.execute()
    finally:  # a failed run is kept too, to show where it stopped
        nbformat.write(notebook, target)
        html, _ = HTMLExporter().from_notebook_node(notebook)
        target.with_suffix(".html").write_text(html, encoding="utf-8")
    return target


def execute_all(names: Sequence[str] | None = None, timeout: int = 3600) -> None:
    """``notebooks`` command: execute the chosen notebooks at the current scale, in order."""
    try:
        import nbclient  # noqa: F401 - only to give a clear message when it is missing
    except ImportError:
        raise SystemExit("executing notebooks needs the dev extra: pip install -e '.[dev]'")
    from nbclient.exceptions import CellExecutionError

    scale = config.scale()
    failed = []
    for path in _select(names):
        print(f"executing {path.name} (scale {scale}) ...", flush=True)
        try:
            print(f"  wrote {execute(path, timeout)}", flush=True)
        except CellExecutionError as error:
            print(f"  failed: {path.name}\n{error}", file=sys.stderr)
            failed.append(path.name)
    if failed:
        raise SystemExit(f"notebooks failed: {', '.join(failed)}")

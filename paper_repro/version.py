"""The kit's version, in a module of its own so that any layer can read it.

The package root (``paper_repro/__init__.py``) re-exports it as ``paper_repro.__version__``; a
module below the root imports it from here, since the root sits above every layer (it registers
the environments). Keep it equal to ``version`` in ``pyproject.toml``.
"""

__version__ = "0.1.0"

"""Test-session defaults: run at smoke scale unless the caller chose a scale.

Set before any test imports the package, and inherited by subprocesses and notebook kernels.
"""

import os

os.environ.setdefault("PAPER_REPRO_SCALE", "smoke")

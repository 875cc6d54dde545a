"""Test-session defaults, set before any test imports the package.

- Smoke scale unless the caller chose a scale.
- Env outputs checked for NaN/inf every step (``PAPER_REPRO_CHECK_FINITE``, like SB3's VecCheckNan).
- Outputs go to a temporary project root (``PAPER_REPRO_ROOT``), so running the tests never
  rewrites the checkout's figures, tables or results; shipped checkpoints and results are
  still read from the checkout through ``paths.shipped``.

Both are inherited by subprocesses and notebook kernels.
"""

import atexit
import os
import shutil
import tempfile

os.environ.setdefault("PAPER_REPRO_SCALE", "smoke")
os.environ["PAPER_REPRO_CHECK_FINITE"] = "1"
if "PAPER_REPRO_ROOT" not in os.environ:
    _root = tempfile.mkdtemp(prefix="paper_repro_test_root_")
    os.environ["PAPER_REPRO_ROOT"] = _root
    atexit.register(shutil.rmtree, _root, ignore_errors=True)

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


import pytest  # noqa: E402  (after the environment defaults above)


@pytest.fixture
def intervention_seeds(monkeypatch):
    """``set_seeds({module: {seed: folder}})`` makes those the trained seeds of ``table-interventions``' pipelines
    and leaves every other pipeline without one, so a test does not depend on which seeds are shipped."""
    from paper_repro.experiments import table_interventions

    def set_seeds(found):
        for module in table_interventions.PIPELINES.values():
            monkeypatch.setattr(module, "seed_folders", lambda folders=dict(found.get(module, {})): folders)

    return set_seeds

"""Issue 12: tables identical run to run on one machine; reproduce-check judges every cell."""

from __future__ import annotations

import csv
import io

import pytest

from paper_repro import paths
from paper_repro.experiments import reproduce_check, table_ll


@pytest.fixture
def root(tmp_path, monkeypatch):
    monkeypatch.setenv(paths.ROOT_ENV_VAR, str(tmp_path))
    monkeypatch.setenv("PAPER_REPRO_SCALE", "smoke")
    return tmp_path


@pytest.mark.parametrize(("committed", "rerun", "verdict"), [
    ("19/20 (76-99 %)", "19/20 (76-99 %)", "same"),
    ("19/20 (76-99 %)", "18/20 (66-97 %)", "within"),  # 90 % lies in 19/20's interval (76-99 %)
    ("19/20 (76-99 %)", "14/20 (48-85 %)", "outside"),
    ("19/20", "19/22", "outside"),  # another episode count is another protocol
    ("1/20", "0/20", "within"),  # one episode at the edge: 1/20 (5 %) lies in 0/20's interval (0-16 %)
    ("0/20", "1/20", "within"),
    ("0/20", "5/20", "outside"),  # 25 %: outside 0/20's 0-16 %, and 0 % outside 5/20's 11-47 %
    ("20/20", "16/20", "outside"),  # 80 %: below 20/20's 84-100 %, and 100 % above 16/20's 58-92 %
    ("16.599", "16.61", "within"),
    ("16.599", "16.9", "outside"),
    ("0", "0.0", "within"),
    ("RRT* + PD", "PF + PD", "outside"),
])
def test_cells_are_judged_by_the_stated_tolerances(committed, rerun, verdict):
    assert reproduce_check.judge(committed, rerun)[0] == verdict


def test_a_table_is_identical_run_to_run_and_reproduce_check_says_so(root, capsys):
    first = table_ll.run()  # smoke scale: the LL policy on the protocol goals
    written = {suffix: (paths.tables_dir() / f"table_ll.{suffix}").read_bytes() for suffix in ("md", "csv", "tex")}
    assert first["summary"]["episodes"] > 0
    cells = reproduce_check.main(["table-ll"])  # reruns into build/reproduce-check, compares
    assert cells and all(cell.verdict == "same" for cell in cells)
    rerun = root / "build" / "reproduce-check" / "build" / "smoke" / "figures"
    for suffix, content in written.items():
        assert (rerun / f"table_ll.{suffix}").read_bytes() == content  # byte for byte
        assert (paths.tables_dir() / f"table_ll.{suffix}").read_bytes() == content  # the reference untouched
    assert "0 outside" in capsys.readouterr().out
    # A committed cell the rerun cannot reproduce fails the check, naming the cell.
    reference = paths.tables_dir() / "table_ll.csv"
    rows = list(csv.reader(io.StringIO(reference.read_text())))
    column = rows[0].index("Mean pos. error (cm)")
    rows[-1][column] = f"{float(rows[-1][column]) * 1.05:.4g}"  # 5 % off
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    reference.write_text(buffer.getvalue())
    with pytest.raises(SystemExit, match="1 cell"):
        reproduce_check.main(["table-ll"])
    assert "OUTSIDE table_ll row 2 [Mean pos. error (cm)]" in capsys.readouterr().out

"""docs/protocol.md says what the code does: its rule table is the code's."""

from __future__ import annotations

from pathlib import Path

from model.io.ruledoc import with_table
from tests.helpers import run_cli

DOC = Path(__file__).resolve().parents[1] / "docs" / "protocol.md"


def test_the_rule_table_in_the_docs_is_the_one_in_the_code():
    text = DOC.read_text(encoding="utf-8")
    assert text == with_table(text), "run: python -m model rules --update docs/protocol.md"


def test_updating_a_document_without_the_table_s_markers_refuses_and_leaves_it_alone(tmp_path):
    # (the table used to be appended to such a document, its text run into the table)
    doc = tmp_path / "notes.md"
    doc.write_text("my notes\n", encoding="utf-8")
    result = run_cli("rules", "--update", doc)
    assert result.returncode == 2
    assert result.stderr.strip().endswith("region to fill") and result.stderr.count("\n") == 1
    assert doc.read_text(encoding="utf-8") == "my notes\n"

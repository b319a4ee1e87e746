"""docs/protocol.md says what the code does: its rule table is the code's."""

from __future__ import annotations

from pathlib import Path

from model.io.ruledoc import with_table

DOC = Path(__file__).resolve().parents[1] / "docs" / "protocol.md"


def test_the_rule_table_in_the_docs_is_the_one_in_the_code():
    text = DOC.read_text(encoding="utf-8")
    assert text == with_table(text), "run: python -m model rules --update docs/protocol.md"

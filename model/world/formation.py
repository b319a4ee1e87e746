"""The three shapes a formation can take (the state variable F of section 3.3.1)."""

from __future__ import annotations

from enum import StrEnum


class Formation(StrEnum):
    """F: the formation being performed."""

    LINE = "line"
    WEDGE = "wedge"
    COLUMN = "column"

"""pytest fixtures shared by the tests (their helper functions are in ``helpers.py``)."""

from __future__ import annotations

import pytest


@pytest.fixture
def tmp_out(tmp_path):
    """A fresh output folder."""
    return tmp_path

"""The test tiers: every slow-tier pattern still names a test, and --quick leaves them out."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from conftest import COLLECTED, SLOW_TIERS, matches, tier_of

ROOT = Path(__file__).resolve().parents[1]


def test_every_slow_tier_pattern_names_a_collected_test(request):
    collected = request.config.stash[COLLECTED]
    files = {nodeid.removeprefix("tests/").split("::")[0] for nodeid, _ in collected}
    for tier, (_, patterns) in SLOW_TIERS.items():
        for pattern in patterns:
            if pattern.startswith("fixture:") and len(files) < 10:
                continue  # (a run of a few files may hold no test using the fixture)
            if pattern.startswith("fixture:") or pattern.split("::")[0] in files:
                assert any(matches(pattern, n, f) for n, f in collected), f"{tier}: {pattern}"


def test_a_test_is_in_one_tier_or_the_fast_one():
    assert tier_of("tests/test_app.py::test_a_user_resets", fixtures=["server"]) == "browser"
    assert tier_of("tests/test_verify.py::test_the_sweeps_are_named") == "exploration"
    assert tier_of("tests/test_tiers.py::test_a_test_is_in_one_tier_or_the_fast_one") is None
    assert tier_of("tests/test_cli.py::test_x", {"run_cli", "len"}) == "commands"
    assert tier_of("tests/test_cli.py::test_x", {"len"}) is None


def test_quick_leaves_the_slow_tiers_out_and_keeps_the_rest():
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "--quick", "--collect-only", "-q",
         "tests/test_app.py", "tests/test_verify.py", "tests/test_tiers.py"],
        cwd=ROOT, capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr
    collected = [line for line in out.stdout.splitlines() if "::" in line]
    assert collected and all(tier_of(line) is None for line in collected)
    assert any(line.startswith("tests/test_app.py::") for line in collected)
    assert "deselected" in out.stdout

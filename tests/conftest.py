"""pytest set-up shared by the tests: the slow tiers and ``--quick``, and the shared fixtures.

Helper functions are in ``helpers.py``. Every test is in the fast tier unless a row of
``SLOW_TIERS`` names it; ``pytest --quick`` (``./scripts/test --quick``) leaves the slow tiers
out, and ``pytest -m browser`` (or any tier's name) runs one tier alone.
"""

from __future__ import annotations

from collections.abc import Iterable
from fnmatch import fnmatchcase

import pytest

#: The slow tiers: marker -> (what its tests need or do, the tests it holds as patterns of
#: ``file::test`` names, parameters included, or ``fixture:NAME`` for every test using that
#: fixture). ``tests/test_tiers.py`` checks each pattern still names a test.
SLOW_TIERS: dict[str, tuple[str, tuple[str, ...]]] = {
    "browser": (
        "drives the view in headless Chromium",
        ("fixture:server",),
    ),
    "notebook": (
        "executes the notebooks (nbconvert, JupyterLab) or imports the plotting stack afresh",
        ("test_notebooks.py::*", "test_notebooks_lab.py::*"),
    ),
    "dask": (
        "starts a Dask cluster or talks to a scheduler",
        ("test_batch.py::*dask*", "test_batch.py::*scheduler*"),
    ),
    "exploration": (
        "explores a state space: the verify sweeps and their records",
        ("test_verify.py::*", "test_verify_faults.py::*"),
    ),
    "end_to_end": (
        "runs a shipped command or sweep end to end, in subprocesses",
        (
            "fixture:results_folder",
            "test_batch.py::test_smoke_sweep_end_to_end_*",
            "test_batch.py::test_resume_after_kill_9_*",
            "test_batch.py::test_ctrl_c_*",
            "test_batch.py::test_results_folders_are_left_out_by_git",
            "test_baselines.py::test_the_measured_table_is_the_runs_means",
            "test_table41_spatial.py::test_the_whole_report_is_written_*",
            "fixture:both_regimes_report",
        ),
    ),
    "long": (
        "long hypothesis searches and runs at scale",
        (
            "test_spatial_rest.py::test_every_spatial_run_comes_to_rest_*",
            "test_properties.py::test_every_scenario_comes_to_rest_*",
        ),
    ),
}


#: Every test collected in this session, before --quick leaves any out: (node id, fixtures).
COLLECTED = pytest.StashKey[list[tuple[str, tuple[str, ...]]]]()


#: A test that calls one of these starts a new Python process (about 2 s each, the imports):
#: it is in the ``commands`` tier unless a row above names it.
LAUNCHERS = frozenset({"run_cli", "batch_cli", "subprocess"})
COMMANDS = "commands"


def matches(pattern: str, nodeid: str, fixtures: Iterable[str] = ()) -> bool:
    """Whether a tier's pattern names this test (its node id, the fixtures it uses)."""
    if pattern.startswith("fixture:"):
        return pattern.removeprefix("fixture:") in fixtures
    return fnmatchcase(nodeid.removeprefix("tests/"), pattern)


def tier_of(nodeid: str, calls: Iterable[str] = (), fixtures: Iterable[str] = ()) -> str | None:
    """The slow tier of a test (its node id, the names its code uses, its fixtures), or None:
    the fast tier."""
    fixtures = tuple(fixtures)
    for tier, (_, patterns) in SLOW_TIERS.items():
        if any(matches(pattern, nodeid, fixtures) for pattern in patterns):
            return tier
    return COMMANDS if LAUNCHERS & set(calls) else None


def _fixtures(item: pytest.Item) -> list[str]:
    return list(getattr(item, "fixturenames", ()))


def _calls(item: pytest.Item) -> frozenset[str]:
    function = getattr(item, "function", None)
    return frozenset(function.__code__.co_names) if function is not None else frozenset()


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--quick",
        action="store_true",
        help="the fast tier only: leave out "
        + ", ".join([*SLOW_TIERS, COMMANDS])
        + " (tests/conftest.py)",
    )


def pytest_configure(config: pytest.Config) -> None:
    tiers = {tier: why for tier, (why, _) in SLOW_TIERS.items()}
    tiers[COMMANDS] = "starts the command line in a new Python process (tests/conftest.py)"
    for tier, why in tiers.items():
        config.addinivalue_line("markers", f"{tier}: {why} (a slow tier, left out by --quick)")


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    config.stash[COLLECTED] = [(item.nodeid, tuple(_fixtures(item))) for item in items]
    quick, kept, left = config.getoption("--quick"), [], []
    for item in items:
        tier = tier_of(item.nodeid, _calls(item), _fixtures(item))
        if tier is not None:
            item.add_marker(tier)
        (left if quick and tier is not None else kept).append(item)
    if left:
        config.hook.pytest_deselected(items=left)
        items[:] = kept


@pytest.fixture
def tmp_out(tmp_path):
    """A fresh output folder."""
    return tmp_path

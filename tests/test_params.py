"""The parameter table (model.params.KEYWORDS) is the one list of keywords everything reads."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import pytest

from model import KEYWORDS, FormationModel
from model.io.cli import build_parser
from model.params import BY_NAME, SCENARIO_KEYS, check_keywords, check_value


def test_the_models_signature_is_the_table_keyword_for_keyword():
    params = list(inspect.signature(FormationModel.__init__).parameters.values())[1:]
    assert [p.name for p in params] == [k.name for k in KEYWORDS]
    assert {p.name: p.default for p in params} == {k.name: k.default for k in KEYWORDS}


def test_every_keyword_with_a_flag_reaches_the_model_from_the_command_line():
    run = build_parser()._subparsers._group_actions[0].choices["run"]
    dests = {a.dest for a in run._actions}
    assert {k.name for k in KEYWORDS if k.flag} <= dests
    args = build_parser().parse_args(["run", "--spacing", "2.5", "--beacon-range", "7"])
    assert (args.spacing, args.beacon_range) == (2.5, 7.0)


def test_scenario_keys_are_the_table_s_scenario_keywords_and_a_description():
    assert set(SCENARIO_KEYS) == {k.name for k in KEYWORDS if k.in_scenario} | {"description"}
    assert list(SCENARIO_KEYS) == sorted(SCENARIO_KEYS)


@pytest.mark.parametrize("keyword", KEYWORDS, ids=lambda k: k.name)
def test_every_default_passes_its_own_check(keyword):
    check_value(keyword.name, keyword.default)


@pytest.mark.parametrize(
    ("name", "value"),
    [("latency", 0), ("formation", "circle"), ("switches", 5), ("trace", "yes"), ("rng", 1.5)],
)
def test_a_bad_value_is_one_line_naming_it(name, value):
    with pytest.raises(ValueError, match=f"^{name}.*{value!r}.*expected") as info:
        check_value(name, value)
    assert "\n" not in str(info.value)
    assert BY_NAME[name].doc


def test_an_unknown_keyword_is_named_with_the_allowed_ones():
    with pytest.raises(ValueError, match="unknown keyword 'colour'; allowed: n_agents, formation"):
        check_keywords({"colour": "red"})


def test_the_readme_s_keyword_table_names_every_keyword_and_no_other():
    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")
    table = readme.split("| keyword | meaning | default |", 1)[1].split("\n\n", 1)[0]
    rows = [line.split("|")[1:3] for line in table.splitlines()[1:]]
    first = {n for key, _ in rows for n in re.findall(r"`(\w+)`", key)}
    anywhere = {n for key, meaning in rows for n in re.findall(r"`(\w+)`", key + meaning)}
    assert first <= set(BY_NAME), "the README's table names a keyword the model lacks"
    assert set(BY_NAME) <= anywhere, "add the keyword's line to the README's table"

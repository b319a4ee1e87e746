"""The controller's Petri net, generated from the rule table: PNML read back by a Petri-net
library, the drawings in docs/ in sync, the table checks in docs/verification.md in sync."""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET

import pytest
from helpers import ROOT

from model.protocol.rules import TABLE
from model.verify.petri import draw, files, pnml
from model.verify.petri.checks import explore_small, report
from model.verify.petri.net import VARIABLES, build, place, reachability, starts

DOCS = ROOT / "docs"


@pytest.fixture(scope="module")
def net():
    return build()


@pytest.mark.filterwarnings("ignore:the Petri net has been imported without a specified final")
def test_the_pnml_reads_back_through_pm4py(net, tmp_path):
    import pm4py  # pinned in the test extra (requirements.lock)

    path = tmp_path / "controller.pnml"
    pnml.write(net, path)
    read, initial, _ = pm4py.read_pnml(str(path))
    names = {p.name: p for p in read.places}
    # pm4py keeps the ids as names; the readable names are in our file's <name> elements
    assert len(read.places) == len(net.places)
    labels = sorted(t.label for t in read.transitions)
    ours = sorted(
        pnml.transition_name(t) + (f" if {t.conds}" if t.conds else "") for t in net.transitions
    )
    assert labels == ours
    ids = {p: f"p{k}" for k, p in enumerate(net.places)}
    ids.update({t.id: f"t{k}" for k, t in enumerate(net.transitions)})
    arcs = sorted((a.source.name, a.target.name, a.weight) for a in read.arcs)
    assert arcs == sorted((ids[s], ids[d], w) for s, d, w in net.arcs())
    marked = {place(v, value) for v, value in zip(VARIABLES, net.initial, strict=True)}
    assert {p.name: n for p, n in initial.items()} == {ids[p]: 1 for p in marked}
    assert set(names) == set(ids[p] for p in net.places)


def test_every_row_is_in_the_net_and_every_arc_names_a_place(net):
    assert {t.row for t in net.transitions} == set(range(len(TABLE)))
    places = set(net.places)
    for src, dst, weight in net.arcs():
        assert weight >= 1
        assert src in places or dst in places


def test_the_drawings_in_the_docs_are_the_generated_ones():
    for which in draw.TABLES:
        dot = DOCS / "petri" / f"net-{which}.dot"
        assert dot.read_text(encoding="utf-8") == draw.dot_source(which), (
            "run: python -m model verify --net docs/petri"
        )
        svg = ET.parse(DOCS / "petri" / f"net-{which}.svg")
        texts = {el.text for el in svg.iter() if el.tag.endswith("text")}
        rows = [r for r in TABLE if which == "whole" or draw.table_of(r) == which]
        assert rows
        for rule in rows:
            assert rule.label in texts, (which, rule.label)


@pytest.mark.skipif(shutil.which("dot") is None, reason="Debian's graphviz is not installed")
def test_the_balance_drawing_renders_to_the_committed_svg(tmp_path):
    dot = tmp_path / "net-balance.dot"
    dot.write_text(draw.dot_source("balance"), encoding="utf-8")
    svg = subprocess.run(["dot", "-Tsvg", str(dot)], capture_output=True, text=True, check=True)
    assert svg.stdout == (DOCS / "petri" / "net-balance.svg").read_text(encoding="utf-8")


def test_the_readme_links_the_drawings():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for which in draw.TABLES:
        assert f"docs/petri/net-{which}.svg" in readme


@pytest.fixture(scope="module")
def checked():
    return report(explore_small(), ROOT)


def test_every_explored_firing_is_an_edge_of_the_nets_reachability_graph(checked, net):
    graph = reachability(net, starts())
    edges = {(m, label, nxt) for m, succ in graph.items() for label, nxt in succ}
    seen = {(b, TABLE[row].label, a) for b, _, row, a in checked.exploration.firings}
    assert seen and seen <= edges
    assert {b for b, *_ in checked.exploration.firings} <= set(graph)


def test_no_explored_pair_lacks_a_row_and_only_q_shadows_another(checked):
    assert all(row is not None for _, _, row, _ in checked.exploration.firings)
    # Where two rows hold, it is q (the member met, on the newcomer's first hop) before i / l.
    assert {rows for _, _, rows in checked.exploration.ambiguous} <= {("q", "i"), ("q", "l")}


def test_the_table_checks_in_the_docs_are_the_generated_ones(checked):
    text = (DOCS / "verification.md").read_text(encoding="utf-8")
    assert text == files.with_section(text, "\n".join(checked.lines())), (
        "run: python -m model verify --net docs/petri --write-docs docs/verification.md"
    )

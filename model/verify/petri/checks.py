"""Checks of the rule table itself, and of the net against the states the exploration visited."""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

from model.protocol.rules import TABLE, Rule
from model.protocol.state import Formation
from model.verify.cases import SMALL_CASE_LIMIT, SMALL_MAX_STATES, pattern_case, sweep
from model.verify.explore import explore
from model.verify.petri.net import VARIABLES, Net, build, reachability, starts

#: Runs of the timed model that reach rows the explored cases do not (failures, heals).
SCENARIO_RUNS: tuple[tuple[str, dict], ...] = (
    ("scenarios/failures.json", {}),
    ("scenarios/failures.json", {"fail_target": "leader", "failures": 1}),
    ("scenarios/failures.json", {"fail_target": "left_end", "leaves": 1}),
)
#: Explored besides the small sweep: joins behind a left follower (rows e', t, l).
REACH = (("wedge", 3, ("L1", "L1")), ("line", 3, ("L1", "L1")), ("wedge", 5, ("L2",)))
#: Why a row exists when neither the explored cases nor the scenario runs fire it.
WHY: dict[str, str] = {
    "x8": "the mirror of x7: a left join's R-forward wave passes L1 uncounted and meets the "
    "old leader after a balance to the left made it R1. It needs a left-heavy formation; "
    "the explored bases are built by joins at the leader, which go right, so none is",
    "x21": "defensive: a Silence or Leave notice about an agent that is no longer a "
    "neighbour (a second notice about a member already bridged past). No explored case "
    "has failures yet, and the scripted failure runs send one notice per departure",
    "x26": "the leader fails with a left follower but no right follower. Joins never build "
    "such a formation (the first join goes right); only departures do, and no shipped "
    "scenario makes one before the leader fails",
}


def _when_overlap(a: Rule, b: Rule) -> bool:
    for var in VARIABLES:
        if var in a.when and var in b.when:
            va = a.when[var] if isinstance(a.when[var], frozenset) else {a.when[var]}
            vb = b.when[var] if isinstance(b.when[var], frozenset) else {b.when[var]}
            if not set(va) & set(vb):
                return False
    return True


def _conds_clash(a: Rule, b: Rule) -> bool:
    """True when one row requires a predicate the other forbids."""
    pa = {c.lstrip("!"): c.startswith("!") for c in a.conds}
    return any(c.lstrip("!") in pa and pa[c.lstrip("!")] != c.startswith("!") for c in b.conds)


def static_overlaps() -> list[tuple[str, str, str]]:
    """Pairs of non-deferral rows whose guards the table alone does not tell apart.

    Table order settles them (the first row fires); whether both can hold in a reachable
    state is what the exploration checks (``Exploration.ambiguous``).
    """
    rows = [r for r in TABLE if "DEFER" not in r.actions]
    out = []
    for a, b in combinations(rows, 2):
        common = a.signals & b.signals
        if common and _when_overlap(a, b) and not _conds_clash(a, b):
            out.append((a.label, b.label, ", ".join(sorted(str(s) for s in common))))
    return out


@dataclass
class Exploration:
    """What the explored cases did: firings, ambiguous guards, rows fired."""

    cases: int = 0
    states: int = 0
    firings: set[tuple] = field(default_factory=set)
    ambiguous: set[tuple] = field(default_factory=set)

    def rows_fired(self) -> Counter[int]:
        """How many distinct firings each row (by table index) was seen in."""
        return Counter(row for _, _, row, _ in self.firings if row is not None)


def explore_small() -> Exploration:
    """Run the small sweep and the REACH cases, recording every firing."""
    out = Exploration()
    extra = [pattern_case(Formation(s), base, targets) for s, base, targets in REACH]
    for case in [c for section in sweep("small") for c in section.cases] + extra:
        result = explore(
            case, record_firings=True, max_states=SMALL_MAX_STATES, time_limit=SMALL_CASE_LIMIT
        )
        if not result.complete:
            raise RuntimeError(f"{case.name()}: the search stopped at the small sweep's cap")
        out.cases += 1
        out.states += result.states
        out.firings |= result.firings
        out.ambiguous |= result.ambiguous
    return out


def scenario_rows(root: Path = Path()) -> set[str]:
    """Row labels the timed model fires in the scenario runs."""
    from model.model import FormationModel

    fired: set[str] = set()
    for path, overrides in SCENARIO_RUNS:
        model = FormationModel.from_scenario(root / path, rng=0, **overrides)
        model.run_to_rest()
        fired |= {label for label, n in model.controller.fired.items() if n}
    return fired


@dataclass
class Report:
    """The table checks and the net's reachability against the exploration."""

    net: Net
    exploration: Exploration
    overlaps: list[tuple[str, str, str]]
    scenario_fired: set[str]

    def lines(self) -> list[str]:
        """The Markdown of the report."""
        ex, net = self.exploration, self.net
        graph = reachability(net, starts())
        edges = {(m, label, nxt) for m, succ in graph.items() for label, nxt in succ}
        seen = {(b, TABLE[row].label, a) for b, _, row, a in ex.firings if row is not None}
        visited = {b for b, *_ in ex.firings} | {a for *_, a in ex.firings}
        outside = sorted(seen - edges)
        pairs = {(b, s) for b, s, _, _ in ex.firings}
        handled = {(b, s) for b, s, row, _ in ex.firings if row is not None}
        deferred = {
            (b, s)
            for b, s, row, _ in ex.firings
            if row is not None and "DEFER" in TABLE[row].actions
        }
        fired = ex.rows_fired()
        dead = [i for i, _ in enumerate(TABLE) if not fired[i]]
        out = [
            "Generated by `python -m model verify --net docs/petri --write-docs "
            "docs/verification.md` from `model/protocol/rules.py` and the small sweep plus "
            f"{len(REACH)} cases of joins behind a left follower "
            f"({ex.cases} cases, {ex.states} states, firings recorded in every one).",
            "",
            "### The net",
            "",
            f"- {len(net.places)} places: {sum(1 for p in net.places if '=' in p)} for the "
            "values of F, R, SF, A, RN, B, "
            f"{sum(1 for p in net.places if p.startswith('in:'))} input-signal places, "
            f"{sum(1 for p in net.places if p.startswith('out:'))} output-signal places and "
            "`kept` (deferred mail).",
            f"- {len(net.transitions)} transitions unfolded from the {len(TABLE)} rows, "
            f"{len(net.arcs())} arcs.",
            "- Drawings: [join](petri/net-join.svg), [balance](petri/net-balance.svg), "
            "[switch](petri/net-switch.svg), [whole](petri/net-whole.svg).",
            "",
            "### Determinism",
            "",
            f"- Statically, {len(self.overlaps)} pairs of non-deferral rows react to a common "
            "signal with guards that the state variables and the predicates' polarities alone "
            "do not tell apart; table order settles each (the first row fires):",
            "",
            "| first row | second row | signal |",
            "|---|---|---|",
            *[f"| {a} | {b} | {s} |" for a, b, s in self.overlaps],
            "",
            f"- In the explored states, an unblocked agent met {len(ex.ambiguous)} "
            "(marking, signal) pairs where more than one non-deferral row held"
            + (
                ": "
                + "; ".join(
                    f"{s} at {'/'.join(m)}: {', '.join(r)}" for m, s, r in sorted(ex.ambiguous)
                )
                if ex.ambiguous
                else "."
            ),
            "",
            "### Completeness",
            "",
            f"- The exploration delivered {len(pairs)} distinct (marking, signal) pairs; "
            f"{len(handled)} were handled by a row "
            f"({len(deferred)} of them deferred by a deferral row x1-x4) and "
            f"{len(pairs - handled)} by none.",
            "",
            "### Dead rows",
            "",
            f"- {len(TABLE) - len(dead)} of the {len(TABLE)} rows fire in the explored states. "
            f"The other {len(dead)}:",
            "",
            "| row | signal | reached by |",
            "|---|---|---|",
        ]
        for i in dead:
            rule = TABLE[i]
            sig = ", ".join(sorted(str(s) for s in rule.signals))
            if len(sig) > 40:
                sig = f"{len(rule.signals)} signals"
            if rule.label in self.scenario_fired:
                why = "the failure scenarios (`" + SCENARIO_RUNS[0][0] + "`, timed runs)"
            else:
                why = WHY.get(rule.label, "**nothing yet**")
            out.append(f"| {rule.label} | {sig} | {why} |")
        out += [
            "",
            "### Reachability of the single-agent net",
            "",
            f"- From the {len(starts())} start markings (a newcomer and a first leader of each "
            f"shape) the net reaches {len(graph)} markings by {len(edges)} (marking, row, "
            "marking) edges (mail is taken to be available; predicates are not modelled).",
            f"- The exploration visited {len(visited)} markings, all reachable in the net: "
            f"{'yes' if visited <= set(graph) else 'NO'}; it fired {len(seen)} distinct "
            f"(marking, row, marking) steps, {len(seen) - len(outside)} of them edges of "
            f"the net's graph"
            + (f"; NOT in the net: {outside[:5]}" if outside else " (all of them)."),
        ]
        return out


def report(exploration: Exploration | None = None, root: Path = Path()) -> Report:
    """The checks, running the small sweep unless its exploration is given."""
    return Report(
        net=build(),
        exploration=exploration if exploration is not None else explore_small(),
        overlaps=static_overlaps(),
        scenario_fired=scenario_rows(root),
    )

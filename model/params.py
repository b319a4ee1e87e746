"""Every FormationModel keyword, once: its default, its meaning, its check, and its flag.

``KEYWORDS`` is the one table of the model's parameters, a row per keyword, as ``rules.py`` is
the one table of the protocol. ``FormationModel``'s signature, the scenario reader's keys, the
flags of ``python -m model run`` and the sweep checks are all read from it; adding a keyword
means adding its row here (and its line in the README). Each row's check judges the value on
its own, with a one-line ``ValueError`` naming it and what is allowed; combinations of values
(``timed_moves`` without a velocity, ``events`` with ``n_agents`` ...) are the model's to judge.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, make_dataclass
from typing import Any

from model.engine.clock import check_clock
from model.engine.engines import ENGINES
from model.engine.network import LATENCY_MODELS
from model.engine.reliable import check_loss
from model.modes.script import (
    ARRIVAL_POLICIES,
    DEPARTURE_TARGETS,
    FAIL_AT,
    FORMATIONS,
    MAX_AGENTS,
    check_nesting,
    check_number,
    parse_events,
    parse_formation,
    parse_switch,
)
from model.modes.search import LOST_RULES
from model.modes.spatial import DRIFT_RULES, MODES
from model.protocol.baselines import PROTOCOLS
from model.world.geometry import check_scale, unit_heading
from model.world.obstacles import parse_obstacles


@dataclass(frozen=True)
class Keyword:
    """One FormationModel keyword: a row of the parameter table."""

    name: str
    default: Any
    doc: str
    check: Callable[[Any, str], object]  # raises ValueError naming the value and what is allowed
    flag: str | None = None  # its flag in ``python -m model run`` (None: scenario files only)
    parse: Callable[[str], Any] | None = None  # how the flag's text becomes a value
    choices: tuple[str, ...] | None = None
    in_scenario: bool = True  # a scenario file may set it
    hint: str = "Any"  # its type, as FormationModel's signature annotates it
    without_events: Any = None  # what None stands for when no scenario events are given


def choice(options: Sequence[str], optional: bool = False) -> Callable[[Any, str], object]:
    """A check: one of these names (or None, if optional)."""

    def check(value: Any, where: str) -> object:
        if value is None and optional:
            return value
        if not isinstance(value, str) or value not in options:
            raise ValueError(f"{where} {value!r}: expected one of {', '.join(options)}")
        return value

    return check


def number(
    *,
    minimum: float = 0.0,
    strict: bool = False,
    integer: bool = False,
    optional: bool = False,
    clock: bool = False,
    scale: bool = False,
    maximum: float | None = None,
    why: str = "",
) -> Callable[[Any, str], object]:
    """A check: a finite number at or above (strict: above) a minimum (or None, if optional);
    with ``clock``, a time the clock can count; with ``scale``, a length or speed in range."""

    def check(value: Any, where: str) -> object:
        if value is None and optional:
            return value
        value = check_number(
            value, where, minimum=minimum, strict=strict, integer=integer, maximum=maximum, why=why
        )
        if clock:
            check_clock(value, where)
        if scale:
            check_scale(value, where)
        return value

    return check


def boolean(value: Any, where: str) -> object:
    """A check: true or false."""
    if not isinstance(value, bool):
        raise ValueError(f"{where} {value!r}: expected true or false")
    return value


def optional_boolean(value: Any, where: str) -> object:
    """A check: true, false or None (the default that depends on the run)."""
    if value is not None and not isinstance(value, bool):
        raise ValueError(f"{where} {value!r}: expected true, false or None")
    return value


def seed(value: Any, where: str) -> object:
    """A check: a non-negative integer seed or None."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
        raise ValueError(f"{where} {value!r}: expected a non-negative integer seed or None")
    return value


def switch_script(value: Any, where: str) -> object:
    """A check: switch orders 'FORMATION@T' (a string, or a list of them or of pairs)."""
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, Sequence) or isinstance(items, bytes | bytearray):
        raise ValueError(f"{where} {value!r}: expected a list of 'FORMATION@T' orders")
    for i, spec in enumerate(items):
        parse_switch(spec, f"{where}[{i}]")
    return value


def events(value: Any, where: str) -> object:
    """A check: None, or a list of scenario events."""
    return value if value is None else parse_events(value, where)


def heading(value: Any, where: str) -> object:
    """A check: a non-zero 2-vector."""
    return unit_heading(value)


def formation(value: Any, where: str) -> object:
    """A check: line, column or wedge."""
    return parse_formation(value, where)


def obstacles(value: Any, where: str) -> object:
    """A check: a list of circle / rect obstacles."""
    return parse_obstacles(value, where)


def loss(value: Any, where: str) -> object:
    """A check: a loss probability in [0, 0.5)."""
    return check_loss(value)


def _on_off(text: str) -> bool:
    """A boolean flag's value."""
    if text.lower() in ("true", "1", "yes", "on"):
        return True
    if text.lower() in ("false", "0", "no", "off"):
        return False
    raise ValueError(f"{text!r}: expected true or false")


#: The model's keywords, in the order of FormationModel's signature.
KEYWORDS: tuple[Keyword, ...] = (
    Keyword("n_agents", None, "N, all agents, the initial leader included (11 without events)",
            number(minimum=1, integer=True, optional=True, maximum=MAX_AGENTS,
                   why="every arrival is built up front: more would exhaust memory"),
            "--agents", int, in_scenario=True,
            without_events=11,
            hint="int | None"),
    Keyword("formation", "wedge", "the initial formation F", formation, "--formation",
            choices=FORMATIONS,
            hint="str"),
    Keyword("arrival", None, "which member each newcomer meets (random without events)",
            choice(ARRIVAL_POLICIES, optional=True), "--arrival", choices=ARRIVAL_POLICIES,
            in_scenario=False, without_events="random",
            hint="str | None"),
    Keyword("arrival_interval", 20.0, "time between arrivals (0: all at once)", number(clock=True),
            "--arrival-interval", float, in_scenario=False,
            hint="float"),
    Keyword("latency", 1.0, "message latency (mean, for the random models)",
            number(strict=True, clock=True), "--latency", float,
            hint="float"),
    Keyword("latency_model", "constant", "constant, uniform (0.5-1.5 latency) or exponential",
            choice(LATENCY_MODELS), "--latency-model", choices=LATENCY_MODELS,
            hint="str"),
    Keyword("spacing", 1.0, "d, the distance between neighbouring slots",
            number(strict=True, scale=True), "--spacing", float,
            hint="float"),
    Keyword("heading", (0.0, 1.0), "the formation's heading, a 2-vector", heading,
            hint="Sequence[float]"),
    Keyword("switches", (), "switch orders 'FORMATION@T' given to the leader", switch_script,
            "--switch", in_scenario=False,
            hint="Sequence[str | tuple[str, float]]"),
    Keyword("events", None, "explicit scenario events instead of n_agents and arrival", events,
            hint="Sequence[Mapping[str, Any] | ScriptEvent] | None"),
    Keyword("sequential", False, "each arrival waits for rest, then arrival_interval", boolean,
            "--sequential", _on_off, in_scenario=False,
            hint="bool"),
    Keyword("formation_velocity", 0.0, "fv, the formation's speed along its heading",
            number(scale=True), "--formation-velocity", float,
            hint="float"),
    Keyword("timed_moves", False, "moves take distance / fv instead of completing at once",
            boolean, "--timed-moves", _on_off,
            hint="bool"),
    Keyword("mode", "scripted", "scripted arrivals, or spatial search by beacons",
            choice(MODES), "--mode", choices=MODES,
            hint="str"),
    Keyword("searching_velocity", 1.0, "sv, the free agents' speed (spatial mode)",
            number(strict=True), "--searching-velocity", float,
            hint="float"),
    Keyword("beacon_period", 1.0, "time between the members' HELLO beacons",
            number(strict=True, clock=True), "--beacon-period", float,
            hint="float"),
    Keyword("beacon_range", None, "distance within which a beacon is heard (spatial mode; "
            "default 30 up to 11 agents, 30·√(n/11) beyond)",
            number(strict=True, optional=True), "--beacon-range", float,
            hint="float | None"),
    Keyword("workspace", None, "side of the square free agents scatter in (spatial mode; "
            "default 20 up to 11 agents, 20·√(n/11) beyond)",
            number(strict=True, optional=True), "--workspace", float,
            hint="float | None"),
    Keyword("contact_range", 1.0, "a free agent this close to a member meets it (spatial mode)",
            number(strict=True), "--contact-range", float,
            hint="float"),
    Keyword("obstacles", (), "circles {'circle': [x, y, r]} and rectangles "
            "{'rect': [x0, y0, x1, y1]} in world coordinates (spatial mode)",
            obstacles,
            hint="Sequence[Mapping[str, Sequence[float]]]"),
    Keyword("recovery_timeout", 60.0, "a member still detouring after this leaves and searches",
            number(strict=True, clock=True), "--recovery-timeout", float,
            hint="float"),
    Keyword("lost", "stay", "a free agent hearing no beacon: stay (section 4.2.2) or walk "
            "on at random (spatial mode)", choice(LOST_RULES), "--lost", choices=LOST_RULES,
            hint="str"),
    Keyword("drift", None, "thesis: each balance moves the formation on; anchored: the "
            "leader stays on the meeting point's track (spatial mode; default thesis up to 11 "
            "agents, anchored beyond)", choice(DRIFT_RULES, optional=True), "--drift",
            choices=DRIFT_RULES,
            hint="str | None"),
    Keyword("balance_first", None, "the leader starts a balance that has come due before "
            "the newcomers it kept while busy (docs/protocol.md section 10; default: spatial "
            "mode beyond 11 agents)", optional_boolean, "--balance-first", _on_off,
            hint="bool | None"),
    Keyword("loss", 0.0, "probability that a transmission is lost, in [0, 0.5)", loss,
            "--loss", float,
            hint="float"),
    Keyword("beacon_timeout", None, "a neighbour silent this long is taken for failed "
            "(default 2.5 beacon periods)", number(strict=True, optional=True, clock=True),
            "--beacon-timeout", float,
            hint="float | None"),
    Keyword("failures", 0, "members that fail one at a time after assembly",
            number(integer=True), "--failures", int, in_scenario=False,
            hint="int"),
    Keyword("leaves", 0, "members that leave one at a time after assembly",
            number(integer=True), "--leaves", int, in_scenario=False,
            hint="int"),
    Keyword("fail_target", "random", "whom those failures and leaves hit",
            choice(DEPARTURE_TARGETS), "--fail-target", choices=DEPARTURE_TARGETS,
            in_scenario=False,
            hint="str"),
    Keyword("fail_at", "rest", "when those strike: at rest after assembly, or at times drawn "
            "over the assembly", choice(FAIL_AT), "--fail-at", choices=FAIL_AT,
            in_scenario=False,
            hint="str"),
    Keyword("trace", False, "keep every message in model.network.trace", boolean,
            in_scenario=False,
            hint="bool"),
    Keyword("rng", None, "the seed of the model's random number generator", seed, "--seed",
            int, in_scenario=False,
            hint="int | None"),
    Keyword("engine", "messages", "messages, or waves: lone joins applied in bulk",
            choice(tuple(ENGINES)), "--engine", choices=tuple(ENGINES), in_scenario=False,
            hint="str"),
    Keyword("protocol", "thesis", "thesis, or a baseline of Table 4.1: assigned, friends, "
            "templates", choice(PROTOCOLS), "--protocol", choices=PROTOCOLS,
            hint="str"),
)  # fmt: skip
BY_NAME: dict[str, Keyword] = {k.name: k for k in KEYWORDS}
DEFAULTS: dict[str, Any] = {k.name: k.default for k in KEYWORDS}
#: The values a run without scenario events uses for keywords left None (n_agents, arrival).
WITHOUT_EVENTS: dict[str, Any] = {
    k.name: k.without_events for k in KEYWORDS if k.without_events is not None
}
#: What a scenario file may hold, in alphabetical order: the keywords it may set, and its own
#: description.
SCENARIO_KEYS: tuple[str, ...] = tuple(
    sorted([*(k.name for k in KEYWORDS if k.in_scenario), "description"])
)


def check_value(name: str, value: Any, where: str | None = None) -> object:
    """One keyword's value judged on its own, or ValueError naming it and what is allowed."""
    keyword = BY_NAME.get(name)
    if keyword is None:
        raise ValueError(f"unknown keyword {name!r}; allowed: {', '.join(BY_NAME)}")
    return keyword.check(value, name if where is None else where)


def check_keywords(given: Mapping[str, Any]) -> dict[str, Any]:
    """Every keyword with its value (the default where none is given), each judged on its own."""
    unknown = [name for name in given if name not in BY_NAME]
    if unknown:
        raise ValueError(f"unknown keyword {unknown[0]!r}; allowed: {', '.join(BY_NAME)}")
    values = {**DEFAULTS, **given}
    for keyword in KEYWORDS:
        keyword.check(values[keyword.name], keyword.name)
    return values


def signature() -> inspect.Signature:
    """FormationModel's signature, keyword by keyword, with the defaults of the table."""
    params = [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD)]
    params += [
        inspect.Parameter(
            k.name, inspect.Parameter.POSITIONAL_OR_KEYWORD, default=k.default, annotation=k.hint
        )
        for k in KEYWORDS
    ]
    return inspect.Signature(params, return_annotation=None)


#: One run's keyword values, every one present (its default where none was given): a frozen
#: dataclass built from the table, so it has exactly the table's fields and defaults.
Params = make_dataclass(
    "Params",
    [(k.name, Any, field(default=k.default)) for k in KEYWORDS],
    frozen=True,
    kw_only=True,
)
Params.__doc__ = "One run's FormationModel keywords, every one present (model.params.KEYWORDS)."
Params.__module__ = __name__


def resolve(given: Mapping[str, Any], positional: Sequence[Any] = ()) -> Any:
    """The Params of these values (defaults for the rest); ValueError naming a bad argument.

    Positional values are taken in the table's order, as the signature lists them.
    """
    if len(positional) > len(KEYWORDS):
        raise ValueError(
            f"{len(positional)} positional arguments: FormationModel takes at most "
            f"{len(KEYWORDS)} ({', '.join(BY_NAME)}); give keywords"
        )
    unknown = [name for name in given if name not in BY_NAME]
    if unknown:
        raise ValueError(f"unknown keyword {unknown[0]!r}; allowed: {', '.join(BY_NAME)}")
    named = dict(zip(BY_NAME, positional, strict=False))
    twice = [name for name in named if name in given]
    if twice:
        raise ValueError(f"{twice[0]} given both by position and as a keyword: give it once")
    for name, value in {**named, **given}.items():
        check_nesting(value, name)
    return Params(**named, **given)


def annotations() -> dict[str, str]:
    """FormationModel.__init__'s annotations, keyword by keyword (as strings, like the rest)."""
    return {**{k.name: k.hint for k in KEYWORDS}, "return": "None"}


def docstring(summary: str) -> str:
    """A docstring: the summary, then every keyword with its default and meaning, in order."""
    lines = [inspect.cleandoc(summary), "", "Keywords (the table model.params.KEYWORDS):"]
    lines += [
        f"    {k.name} = {k.default!r}: {k.doc}"
        + (f" (one of {', '.join(k.choices)})." if k.choices else ".")
        for k in KEYWORDS
    ]
    return "\n".join(lines) + "\n"

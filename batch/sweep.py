"""Sweeps declared as data: a TOML file whose lists expand into a grid and whose seeds replicate.

```toml
description = "what this sweep is for"
seeds = 10                  # replications: seeds 0..9, or an explicit list [3, 7, 11]
time_limit = 120.0          # optional: wall seconds per run before it counts as failed
max_time = 1e7              # optional: model time after which a run stops unfinished

[parameters]                # any FormationModel keyword but events, trace and rng
n_agents = [8, 16, 32]      # a list expands: one value per run
formation = "wedge"         # a scalar stays the same in every run
arrival = ["random", "leader"]
switches = [[], ["line@200", "wedge@400"]]   # switch scripts: a list of scripts

[seeds_by.arrival]          # optional: these values run with their own seeds instead
leader = 1                  # (a policy that draws no random number needs one seed; a
                            # whole number is keyed as a string: [seeds_by.n_agents] "256" = 1)

[[exclude]]                 # optional: grid points left out, each table a pattern: a point
protocol = "templates"      # matching every key is dropped (a list of names: any of them;
switches = ["line@200"]     # for switches, the value is one script)
```

Runs come costliest first (batch.cost), so the biggest start early and the workers finish
together; each run's results depend on its parameters and seed only, never on the order.
"""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from batch.cost import expected_cost
from model import FormationModel
from model import params as keywords
from model.modes.script import MAX_NESTING, check_nesting

TOP_KEYS = (
    *("description", "seeds", "seeds_by", "time_limit", "max_time", "parameters", "exclude"),
)
NOT_SWEPT = ("self", "events", "trace", "rng")
DEFAULTS: dict[str, Any] = {
    name: value for name, value in keywords.DEFAULTS.items() if name not in NOT_SWEPT
}
DEFAULTS.update(keywords.WITHOUT_EVENTS)  # (a sweep gives no events: n_agents 11, random)
PARAMETER_KEYS = tuple(DEFAULTS)
#: Keywords added after results were first stored: at their default they stay out of the run
#: key, so results stored before they existed keep their keys (and a rerun resumes them).
LATER_KEYWORDS = (
    *("loss", "beacon_period", "beacon_timeout", "failures", "leaves", "fail_target"),
    *("mode", "searching_velocity", "beacon_range", "workspace", "contact_range"),
    *("obstacles", "recovery_timeout", "engine", "protocol", "fail_at", "lost", "drift"),
    *("balance_first",),
)

#: Values that compute exactly the same run as another and are keyed as it: engine "compiled"
#: gives the per-message engine's results bit for bit (tests/test_compiled.py, the golden
#: record), so a sweep that moves to it resumes the results stored before.
SAME_RUN: dict[str, dict[Any, Any]] = {"engine": {"compiled": "messages"}}


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: every FormationModel keyword, its seed, and its stable key."""

    params: tuple[tuple[str, Any], ...]
    seed: int
    max_time: float | None = None
    time_limit: float | None = None

    @property
    def kwargs(self) -> dict[str, Any]:
        """The FormationModel keywords of this run."""
        out = dict(self.params)
        out["switches"] = list(out["switches"])
        out["heading"] = tuple(out["heading"])
        return out

    @property
    def key(self) -> str:
        """A stable hash of the parameters and the seed."""
        same = {
            k: SAME_RUN.get(k, {}).get(v, v) if isinstance(v, str) else v for k, v in self.params
        }
        params = {
            k: v
            for k, v in same.items()
            if not (k in LATER_KEYWORDS and canonical(v) == canonical(DEFAULTS[k]))
        }
        return run_key(params, self.seed)


def canonical(value: Any) -> Any:
    """A JSON-stable form of a parameter value (tuples become lists)."""
    if isinstance(value, tuple | list):
        return [canonical(v) for v in value]
    return value


def run_key(params: Mapping[str, Any], seed: int) -> str:
    """sha256 of the canonical JSON of every parameter and the seed, 16 hex digits."""
    text = json.dumps(
        {"params": {k: canonical(params[k]) for k in sorted(params)}, "seed": seed},
        sort_keys=True,
        separators=(",", ":"),
    )
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Sweep:
    """A validated sweep: the grid of parameter values, the seeds, and seeds set per value."""

    name: str
    description: str
    grid: dict[str, list[Any]]
    seeds: tuple[int, ...]
    time_limit: float | None
    max_time: float | None
    source: str  # the TOML text
    seeds_by: dict[str, dict[str, tuple[int, ...]]] = field(default_factory=dict)
    exclude: tuple[dict[str, Any], ...] = ()  # patterns of grid points left out

    def __len__(self) -> int:
        return sum(len(seeds) for _, seeds in self.combinations())

    def combinations(self) -> Iterator[tuple[dict[str, Any], tuple[int, ...]]]:
        """Every point of the grid (all FormationModel keywords) with its seeds, in grid order."""
        keys = list(self.grid)
        for combo in itertools.product(*(self.grid[k] for k in keys)):
            params = {**DEFAULTS, **dict(zip(keys, combo, strict=True))}
            if any(_matches(params, pattern) for pattern in self.exclude):
                continue
            if params["mode"] == "spatial" and "arrival" not in self.grid:
                params["arrival"] = None  # free agents find the formation themselves
            yield params, self.seeds_of(params)

    def seeds_of(self, params: Mapping[str, Any]) -> tuple[int, ...]:
        """The seeds of one grid point: its seeds_by entry if it has one, else the seeds."""
        chosen = {
            (key, str(params[key])): by[str(params[key])]
            for key, by in self.seeds_by.items()
            if _keyable(params[key]) and str(params[key]) in by
        }
        if len(set(chosen.values())) > 1:
            named = " and ".join(f"seeds_by.{k}.{v}" for k, v in chosen)
            raise ValueError(f"{self.name}: {named} give one run different seeds; make them agree")
        return next(iter(chosen.values()), self.seeds)

    def runs(self) -> Iterator[RunSpec]:
        """Every run, costliest first (grid order among equals), each grid point's seeds in turn."""
        points = sorted(
            self.combinations(), key=lambda point: expected_cost(point[0]), reverse=True
        )
        for params, seeds in points:
            frozen = tuple((k, _freeze(params[k])) for k in PARAMETER_KEYS)
            for seed in seeds:
                yield RunSpec(frozen, seed, self.max_time, self.time_limit)


def _matches(params: Mapping[str, Any], pattern: Mapping[str, Any]) -> bool:
    """Whether a grid point matches an exclude pattern on every key it names."""
    for key, wanted in pattern.items():
        value = canonical(params[key])
        if key != "switches" and isinstance(wanted, list):
            if value not in [canonical(w) for w in wanted]:
                return False
        else:
            script = key == "switches" and isinstance(wanted, str)
            if value != canonical([wanted] if script else wanted):
                return False
    return True


def _parse_exclude(value: Any, name: str) -> tuple[dict[str, Any], ...]:
    """[[exclude]] tables: patterns of parameter values, each key a sweep parameter."""
    if not isinstance(value, list) or not all(isinstance(t, dict) and t for t in value):
        raise ValueError(f"{name}: exclude {value!r}: expected [[exclude]] tables of parameters")
    for i, table in enumerate(value):
        unknown = sorted(set(table) - set(PARAMETER_KEYS))
        if unknown:
            raise ValueError(
                f"{name}: exclude[{i}]: unknown parameter {unknown[0]!r}; "
                f"allowed: {', '.join(PARAMETER_KEYS)}"
            )
    return tuple(value)


def _freeze(value: Any) -> Any:
    if isinstance(value, list | tuple):
        return tuple(_freeze(v) for v in value)
    return value


def _expand_switches(value: Any, where: str) -> list[tuple[str, ...]]:
    """Switch scripts: a list whose items are scripts (a string is a one-order script)."""
    if isinstance(value, str):
        return [(value,)]
    if not isinstance(value, list):
        raise ValueError(f"{where} {value!r}: expected a list of switch scripts")
    scripts = []
    for i, item in enumerate(value):
        if isinstance(item, str):
            scripts.append((item,))
        elif isinstance(item, list) and all(isinstance(s, str) for s in item):
            scripts.append(tuple(item))
        else:
            raise ValueError(
                f"{where}[{i}] {item!r}: expected a script, a list of 'FORMATION@T' strings"
            )
    if not scripts:
        raise ValueError(f"{where} is an empty list: nothing to run")
    return scripts


def _check_value(key: str, value: Any, where: str) -> None:
    """One value of one keyword, judged on its own by the model's parameter table."""
    try:
        keywords.check_value(key, list(value) if key == "switches" else value)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


def _check_combinations(sweep: Sweep) -> None:
    """Every point of the grid, judged whole by the model it would build (nothing is run)."""
    for point, _ in sweep.combinations():
        kwargs = RunSpec(tuple(sorted(point.items())), 0).kwargs
        try:
            FormationModel(**kwargs)
        except ValueError as exc:
            varied = ", ".join(f"{k}={point[k]!r}" for k in sweep.grid if len(sweep.grid[k]) > 1)
            raise ValueError(
                f"{sweep.name}: the run with {varied or 'these parameters'}: {exc}"
            ) from None


def parse_sweep(text: str, name: str = "sweep") -> Sweep:
    """A Sweep from TOML text; ValueError with one line naming the bad key and what is allowed."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{name}: not valid TOML ({exc})") from None
    except RecursionError:
        raise ValueError(
            f"{name}: arrays and tables nested deeper than TOML reading allows; expected a "
            "table of parameters with lists of values"
        ) from None
    check_nesting(data, name, MAX_NESTING + 2)
    unknown = sorted(set(data) - set(TOP_KEYS))
    if unknown:
        raise ValueError(f"{name}: unknown key {unknown[0]!r}; allowed: {', '.join(TOP_KEYS)}")
    params = data.get("parameters", {})
    if not isinstance(params, dict):
        raise ValueError(f"{name}: 'parameters' must be a table of FormationModel keywords")
    unknown = sorted(set(params) - set(PARAMETER_KEYS))
    if unknown:
        raise ValueError(
            f"{name}: unknown parameter {unknown[0]!r}; allowed: {', '.join(PARAMETER_KEYS)}"
        )
    grid: dict[str, list[Any]] = {}
    for key, value in params.items():
        where = f"{name}: parameters.{key}"
        if key == "switches":
            values: list[Any] = _expand_switches(value, where)
        elif key == "obstacles":
            # a list of obstacle sets; a list of obstacles alone is one set
            many = isinstance(value, list) and value and all(isinstance(v, list) for v in value)
            values = value if many else [value]
        elif key == "heading":
            values = [tuple(value)] if value and not isinstance(value[0], list) else value
            values = [tuple(v) for v in values]
        elif isinstance(value, list):
            values = value
        else:
            values = [value]
        if not values:
            raise ValueError(f"{where} is an empty list: nothing to run")
        for i, v in enumerate(values):
            _check_value(key, v, f"{where}[{i}]" if len(values) > 1 else where)
        _check_distinct(values, where)
        grid[key] = values
    formations = grid.get("formation", [DEFAULTS["formation"]])
    for formation, script in itertools.product(formations, grid.get("switches", [()])):
        _check_value_pair(formation, script, f"{name}: parameters.switches")
    seeds = _parse_seeds(data.get("seeds", 1), name)
    seeds_by = _parse_seeds_by(data.get("seeds_by", {}), grid, name)
    limit = _optional_positive(data.get("time_limit"), f"{name}: time_limit")
    horizon = _optional_positive(data.get("max_time"), f"{name}: max_time")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ValueError(f"{name}: description {description!r}: expected a string")
    exclude = _parse_exclude(data.get("exclude", []), name)
    sweep = Sweep(name, description, grid, seeds, limit, horizon, text, seeds_by, exclude)
    _check_combinations(sweep)  # (seeds_of raises if two seeds_by entries disagree on a run)
    return sweep


def _check_distinct(values: list[Any], where: str) -> None:
    """Each value of a parameter once: two equal values (1 and 1.0) would be one run twice."""
    for i, value in enumerate(values):
        for j in range(i):
            if values[j] == value:
                raise ValueError(
                    f"{where}: {values[j]!r} and {value!r} are the same value (items {j} and "
                    f"{i}); give each value once"
                )


def _parse_seeds_by(
    value: Any, grid: Mapping[str, list[Any]], name: str
) -> dict[str, dict[str, tuple[int, ...]]]:
    """[seeds_by.PARAMETER] tables: VALUE = seeds, for values of that parameter in the sweep."""
    if not isinstance(value, dict):
        raise ValueError(f"{name}: seeds_by {value!r}: expected [seeds_by.PARAMETER] tables")
    out: dict[str, dict[str, tuple[int, ...]]] = {}
    for key, table in value.items():
        where = f"{name}: seeds_by.{key}"
        if key not in PARAMETER_KEYS:
            raise ValueError(
                f"{name}: seeds_by: unknown parameter {key!r}; allowed: {', '.join(PARAMETER_KEYS)}"
            )
        if not isinstance(table, dict):
            raise ValueError(f"{where} {table!r}: expected a table of VALUE = seeds")
        names = [str(v) for v in grid.get(key, [DEFAULTS[key]]) if _keyable(v)]
        out[key] = {}
        for item, seeds in table.items():
            if item not in names:
                allowed = ", ".join(names) or (
                    "none (only values that are names or whole numbers can be keyed)"
                )
                raise ValueError(
                    f"{where}: {item!r} is not a value of {key} in this sweep; allowed: {allowed}"
                )
            out[key][item] = _parse_seeds(seeds, f"{where}.{item}")
    return out


def _keyable(value: Any) -> bool:
    """Whether a parameter value can key a seeds_by table: a name or a whole number."""
    return isinstance(value, str) or (isinstance(value, int) and not isinstance(value, bool))


def _check_value_pair(formation: str, script: tuple[str, ...], where: str) -> None:
    try:
        FormationModel(n_agents=1, formation=formation, switches=list(script))
    except ValueError as exc:
        raise ValueError(f"{where} {list(script)!r} from {formation!r}: {exc}") from None


def _parse_seeds(value: Any, name: str) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ValueError(f"{name}: seeds {value!r}: expected a count >= 1 or a list of seeds")
        return tuple(range(value))
    if (
        isinstance(value, list)
        and value
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in value)
    ):
        if len(set(value)) != len(value):
            raise ValueError(f"{name}: seeds {value!r}: a seed is listed twice")
        return tuple(value)
    raise ValueError(f"{name}: seeds {value!r}: expected a count >= 1 or a list of seeds >= 0")


def _optional_positive(value: Any, where: str) -> float | None:
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0:
        raise ValueError(f"{where} {value!r}: expected a number > 0")
    return float(value)


def load_sweep(path: str | Path) -> Sweep:
    """A Sweep from a TOML file."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) else "not UTF-8 text"
        raise ValueError(f"sweep {str(path)!r}: cannot read ({reason})") from None
    return parse_sweep(text, f"sweep {path.name!r}")


SHIPPED = Path(__file__).resolve().parent / "sweeps"


def shipped_names() -> list[str]:
    """The names of the shipped sweeps, sorted."""
    return sorted(p.stem for p in SHIPPED.glob("*.toml"))


def resolve_sweep(name_or_path: str) -> Path:
    """A sweep file as given, or a shipped sweep's by name (``default``, ``smoke``)."""
    path = Path(name_or_path)
    if path.exists():
        return path
    if (SHIPPED / f"{name_or_path}.toml").is_file():
        return SHIPPED / f"{name_or_path}.toml"
    names = shipped_names()
    close = difflib.get_close_matches(path.stem, names, n=1)
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    raise ValueError(
        f"sweep {name_or_path!r}: no such file and no shipped sweep of that name{hint}; "
        f"shipped: {', '.join(names)}"
    )

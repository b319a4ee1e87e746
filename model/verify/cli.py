"""``python -m model verify``: the flags, and running one case, a cross-check or a sweep."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from model.modes.script import FORMATIONS
from model.verify import docs
from model.verify.case import MAX_FAULTS, make_case, parse_arrival, read_verify_scenario
from model.verify.explore import explore
from model.verify.properties import verdicts
from model.verify.report import counterexamples, failed, summary

DEFAULT_TRACE = Path("out/verify/counterexample.json")


def add_parser(sub: Any) -> None:
    """Add the ``verify`` subcommand to the CLI's subparsers."""
    p = sub.add_parser("verify", help="explore every delivery order of a small scenario")
    p.add_argument("--scenario", type=Path, help="a JSON scenario (formation, base, events)")
    p.add_argument("--formation", choices=FORMATIONS, help="the shape (default wedge)")
    p.add_argument("--base", type=int, help="members at rest before the events (default 1)")
    p.add_argument(
        "--arrive",
        action="append",
        default=[],
        metavar="MEMBER[@T]",
        help="an arrival: leader, left_end, right_end, random, Lk or Rk (default t=0)",
    )
    p.add_argument("--switch", action="append", default=[], metavar="FORMATION@T")
    p.add_argument(
        "--faults",
        type=int,
        metavar="K",
        help="also let a member or newcomer fail or leave at any state, at most K (1 or 2) "
        "times per path (issue 17); with --sweep: the sweep of faults",
    )
    p.add_argument(
        "--latency-bound",
        type=float,
        metavar="L",
        help="with --faults: a beacon deadline or instant comes only once the mail sent more "
        "than L before it is delivered (default: at any point, as if latency were unbounded)",
    )
    p.add_argument("--plain", action="store_true", help="no sleep sets (every edge taken)")
    p.add_argument("--cross-check", action="store_true", help="run plain and reduced, compare")
    p.add_argument("--max-states", type=int, help="stop after this many states")
    p.add_argument("--time-limit", type=float, help="stop after this many seconds (per case)")
    p.add_argument(
        "--save-trace",
        type=Path,
        default=DEFAULT_TRACE,
        help=f"where a counterexample scenario goes (default {DEFAULT_TRACE})",
    )
    p.add_argument("--sweep", choices=("small", "full"), help="run the shipped sweep of cases")
    p.add_argument("--write-docs", type=Path, help="with --sweep: write the record (Markdown)")
    p.add_argument(
        "--net",
        type=Path,
        metavar="DIR",
        help="write the controller's Petri net (PNML, Graphviz) here and check the table",
    )
    p.add_argument("--quiet", action="store_true", help="no progress lines")


def _case(args: argparse.Namespace) -> Any:
    flags = args.formation is not None or args.base is not None or args.arrive or args.switch
    if args.scenario is not None:
        if flags:
            raise ValueError(
                "--scenario cannot be used with --formation, --base, --arrive, --switch"
            )
        case = read_verify_scenario(args.scenario)[0]
        if args.faults is None and args.latency_bound is None:
            return case
        return make_case(
            **{
                **case.to_json(),
                "faults": case.faults if args.faults is None else args.faults,
                "latency_bound": args.latency_bound,
            }
        )
    events: list[dict[str, Any]] = [parse_arrival(a) for a in args.arrive]
    for spec in args.switch:
        name, sep, t = spec.partition("@")
        if not sep:
            raise ValueError(f"--switch {spec!r}: expected FORMATION@TIME, e.g. line@1")
        try:
            events.append({"t": float(t), "switch": name})
        except ValueError:
            raise ValueError(f"--switch {spec!r}: time {t!r} is not a number") from None
    base = 1 if args.base is None else args.base
    return make_case(args.formation or "wedge", base, events, args.faults or 0, args.latency_bound)


def check_folder(path: Path) -> None:
    """ValueError unless the folder exists or can be made under an existing folder."""
    probe = path
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"--net {str(path)!r}: {str(probe)!r} is a file, not a folder")


def _check(args: argparse.Namespace) -> None:
    if args.faults is not None and not 1 <= args.faults <= MAX_FAULTS:
        raise ValueError(f"--faults {args.faults!r}: expected 1 to {MAX_FAULTS}")
    if args.latency_bound is not None and not args.latency_bound > 0:
        raise ValueError(f"--latency-bound {args.latency_bound!r}: expected a number > 0")
    if args.latency_bound is not None and args.faults is None and args.scenario is None:
        raise ValueError("--latency-bound needs --faults (it bounds mail against timeouts)")
    if args.faults is not None and args.net is not None and args.sweep is None:
        raise ValueError("--faults cannot be used with --net alone (the net has no faults)")
    for flag, value in (("--max-states", args.max_states), ("--time-limit", args.time_limit)):
        if value is not None and value <= 0:
            raise ValueError(f"{flag} {value!r}: expected a number > 0")
    if args.write_docs is not None:
        if args.sweep is None and args.net is None:
            raise ValueError("--write-docs needs --sweep or --net (what it records)")
        if not args.write_docs.parent.is_dir():
            raise ValueError(f"--write-docs {str(args.write_docs)!r}: folder does not exist")
    if args.net is not None and (args.scenario or args.arrive or args.switch or args.base):
        raise ValueError("--net cannot be used with --scenario, --base, --arrive, --switch")
    if args.net is not None:
        check_folder(args.net)
    if args.sweep is not None and (args.scenario or args.arrive or args.switch or args.base):
        raise ValueError("--sweep cannot be used with --scenario, --base, --arrive, --switch")


def cmd_verify(args: argparse.Namespace) -> int:
    """Run the verify subcommand; 0 when every property holds, 1 when one fails."""
    _check(args)
    progress = None if args.quiet else sys.stderr
    if args.net is not None:
        from model.verify.petri import files

        for path in files.write_net(args.net):
            print(f"wrote {path}")
        if args.write_docs is not None:
            files.write_docs(args.write_docs)
            print(f"wrote {args.write_docs}")
        if args.sweep is None:
            return 0
    if args.sweep is not None:
        record = docs.run_sweep(
            args.sweep, args.time_limit, progress, args.faults or 0, args.latency_bound
        )
        print(record.text_summary())
        if args.write_docs is not None:
            docs.write(args.write_docs, record)
            print(f"wrote {args.write_docs}")
        return 1 if record.any_failure else 0
    case = _case(args)
    # With faults the reduction takes every transition as dependent: the plain search is
    # the same graph for less memory.
    runs = [False, True] if args.cross_check else [not (args.plain or case.faults)]
    results = [
        explore(
            case,
            reduced=r,
            max_states=args.max_states,
            time_limit=args.time_limit,
            progress=progress,
        )
        for r in runs
    ]
    for result in results:
        print("\n".join(summary(result)))
    if args.cross_check:
        print("cross-check " + docs.cross_check_line(*results))
    result = results[-1]
    lines = counterexamples(result, args.save_trace)
    if lines:
        print("\n".join(lines))
    bad = failed(verdicts(result)) or (args.cross_check and not docs.same(*results))
    return 1 if bad else 0

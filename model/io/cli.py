"""Command line: ``python -m model run ...`` and ``python -m model demo``."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

from model.model import FormationModel
from model.params import BY_NAME, KEYWORDS, boolean
from model.protocol.controller import ProtocolError
from model.protocol.state import Formation
from model.world import invariants


class OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit 2."""

    def error(self, message: str) -> NoReturn:
        """Print 'PROG: error: MESSAGE' and exit 2."""
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> OneLineParser:
    """The parser for every subcommand."""
    parser = OneLineParser(prog="python -m model", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    run = sub.add_parser("run", help="run one scenario to rest and report it")
    run.add_argument("--scenario", type=Path, help="a JSON scenario file")
    add_keyword_flags(run)
    run.add_argument("--max-time", type=float, help="give up at this time")
    run.add_argument("--json", action="store_true", help="print exactly the snapshot as JSON")
    run.add_argument("--png", type=Path, help="draw the formation at rest to this PNG file")

    rules = sub.add_parser("rules", help="print the rule table as Markdown")
    rules.add_argument("--update", type=Path, help="rewrite the table inside this Markdown file")
    rules.add_argument(
        "--source", metavar="LABEL", help="print the firing code generated for the rows of a label"
    )
    rules.add_argument(
        "--engine",
        choices=("messages", "compiled"),
        default="messages",
        help="with --source: the Python firing (messages) or the kernel code (compiled); "
        "compiled alone prints the whole generated kernel module",
    )

    demo = sub.add_parser("demo", help="the thesis's 11-agent wedge, switched to a line and back")
    demo.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder")
    demo.add_argument("--seed", type=int, default=0, help="random seed (default 0)")

    from model.verify.cli import add_parser as add_verify  # issue 15: the verify subcommand

    add_verify(sub)
    return parser


def add_keyword_flags(run: argparse.ArgumentParser) -> None:
    """One flag per FormationModel keyword that has one (``model.params.KEYWORDS``)."""
    for keyword in KEYWORDS:
        if keyword.flag is None:
            continue
        shown = "none" if keyword.default in (None, ()) else keyword.default
        if keyword.name == "rng":  # a run from the shell is reproducible unless told otherwise
            run.add_argument(keyword.flag, dest="rng", type=int, default=0, help="seed (default 0)")
        elif keyword.name == "switches":
            run.add_argument(
                keyword.flag, dest="switches", action="append", metavar="FORMATION@T",
                help=f"{keyword.doc} (repeat for more)",
            )  # fmt: skip
        elif keyword.check is boolean:
            run.add_argument(
                keyword.flag, dest=keyword.name, action=argparse.BooleanOptionalAction,
                help=f"{keyword.doc} (default {str(shown).lower()})",
            )  # fmt: skip
        else:
            run.add_argument(
                keyword.flag, dest=keyword.name, type=keyword.parse, choices=keyword.choices,
                help=f"{keyword.doc} (default {shown})",
            )  # fmt: skip


#: Flags that say who arrives when, which a scenario's events already say.
NOT_WITH_SCENARIO = ("n_agents", "arrival", "arrival_interval")


def model_from_args(args: argparse.Namespace) -> FormationModel:
    """The model the run flags describe (ValueError for impossible combinations)."""
    given = {
        k.name: getattr(args, k.name)
        for k in KEYWORDS
        if k.flag is not None and getattr(args, k.name) is not None
    }
    if args.scenario is None:
        return FormationModel(**given)
    clash = [BY_NAME[name].flag for name in NOT_WITH_SCENARIO if name in given]
    if clash:
        raise ValueError(f"{clash[0]} cannot be used with --scenario (its events say who arrives)")
    return FormationModel.from_scenario(args.scenario, **given)


def rest_time(snapshot: dict[str, Any]) -> float:
    """When the run came to rest (its last delivery, event or move), else the time it stopped."""
    rest = snapshot["metrics"]["time_to_rest"]
    return snapshot["time"] if rest is None else rest


def summary_lines(snapshot: dict[str, Any]) -> list[str]:
    """A human summary of a snapshot."""
    m = snapshot["metrics"]
    members = [a for a in snapshot["agents"] if a["role"] != "free"]
    leader = next((a["id"] for a in members if a["role"] == "leader"), None)
    problems = invariants.violations(snapshot)
    signals = ", ".join(f"{k} {v}" for k, v in m["messages_by_signal"].items())
    err = m["shape_error_max"]
    heal = m["heal_time"]
    return [
        f"formation   {snapshot['formation']} of {len(members)} agents, leader {leader}, "
        f"{'at rest' if snapshot['at_rest'] else 'NOT at rest'} at t={rest_time(snapshot):g}",
        f"joins       {m['joins']} ({m['joins_left']} left, {m['joins_right']} right)",
        f"balances    {m['balance_maneuvers']} maneuvers, "
        f"{m['leader_reassignments']} leader reassignments, {m['switches']} switches",
        f"messages    {m['messages_total']} total, busiest agent {m['max_messages_per_agent']}",
        f"by signal   {signals}",
        f"shape error max {'n/a' if err is None else f'{err:.3g}'} d",
        *(
            [
                f"spatial     {m['beacons']} beacons, {m['avoidance_episodes']} detours, "
                f"{m['lost_to_timeout']} lost to timeouts, recovery error max "
                f"{_shown(m['recovery_error_max'])} d, rejoin time {_shown(m['rejoin_time'])}"
            ]
            if snapshot.get("mode") == "spatial"
            else []
        ),
        *(
            [
                f"failures    {m['failures']} failed, {m['leaves']} left, heal time mean "
                f"{_shown(heal)}, {m['heal_messages']} heal messages, "
                f"{m['resends']} resends, {m['acks']} acks"
            ]
            if m["failures"] or m["leaves"] or m["resends"] or m["acks"]
            else []
        ),
        "invariants  " + ("all hold" if not problems else "; ".join(problems)),
    ]


def _shown(value: float | None) -> str:
    return "n/a" if value is None else f"{value:.3g}"


def check_output_path(path: Path | None, flag: str) -> None:
    """ValueError unless the file's folder exists, before any work is done."""
    if path is not None and not path.parent.is_dir():
        raise ValueError(f"{flag} {str(path)!r}: folder {str(path.parent)!r} does not exist")


def check_output_folder(path: Path, flag: str) -> None:
    """ValueError unless the folder exists or can be made under an existing folder."""
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir():
        raise ValueError(f"{flag} {str(path)!r}: {str(probe)!r} is a file, not a folder")


def cmd_replay(path: Path) -> int:
    """A scenario with a forced delivery order (``python -m model verify``): replay it exactly."""
    from model.verify import trace

    world, lines, problems = trace.replay(path)
    print("\n".join(lines))
    print("\n".join(summary_lines(world.model.snapshot())))
    if problems:
        print("verify: the replayed order ends in: " + "; ".join(problems))
    return 1 if problems else 0


def cmd_run(args: argparse.Namespace) -> int:
    """Run one scenario to rest."""
    check_output_path(args.png, "--png")
    from model.verify import trace  # a scenario with a forced delivery order (issue 15)

    if trace.is_forced(args.scenario):
        return cmd_replay(args.scenario)
    model = model_from_args(args)
    snapshot = model.run_to_rest(max_time=args.max_time)
    if args.json:
        print(json.dumps(snapshot))
    else:
        print("\n".join(summary_lines(snapshot)))
    if args.png is not None:
        from model.io.draw import draw_panels

        title = f"{snapshot['formation']}, N = {len(snapshot['agents'])}, t = {snapshot['time']:g}"
        draw_panels([(title, snapshot)], args.png)
    return 0 if snapshot["at_rest"] else 1


def run_demo(out: Path, seed: int) -> dict[str, dict[str, Any]]:
    """The thesis's 11 agents: assemble a wedge, switch to a line, then back to a wedge."""
    model = FormationModel(
        n_agents=11,
        formation=Formation.WEDGE.value,
        arrival="random",
        arrival_interval=20.0,
        rng=seed,
    )
    phases = {"wedge assembled": model.run_to_rest()}
    model.order_switch("line")
    phases["switched to line"] = model.run_to_rest()
    model.order_switch("wedge")
    phases["back to wedge"] = model.run_to_rest()
    from model.io.draw import draw_panels

    out.mkdir(parents=True, exist_ok=True)
    draw_panels(
        [(f"{name} (at rest at t = {rest_time(snap):g})", snap) for name, snap in phases.items()],
        out / "demo.png",
        suptitle=f"11 agents arriving at random members every 20 time units (seed {seed})",
    )
    (out / "snapshot.json").write_text(json.dumps(phases["back to wedge"], indent=1))
    return phases


def cmd_demo(args: argparse.Namespace) -> int:
    """Run the demo and print what happened in each phase."""
    check_output_folder(args.out, "--out")
    phases = run_demo(args.out, args.seed)
    for name, snap in phases.items():
        print(f"== {name}")
        print("\n".join("   " + line for line in summary_lines(snap)))
    print(f"wrote {args.out / 'demo.png'} and {args.out / 'snapshot.json'}")
    final = phases["back to wedge"]
    return 0 if not invariants.violations(final) else 1


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input is one line on stderr and exit 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        if args.command == "run":
            return cmd_run(args)
        if args.command == "rules":
            from model.io.ruledoc import markdown_table, with_table

            if args.engine == "compiled":
                from model.engine.compiled.generate import kernel_module_source, row_kernel_source

                label = args.source
                print(kernel_module_source() if label is None else row_kernel_source(label))
            elif args.source is not None:
                from model.protocol.compiled import source_of_label

                print(source_of_label(args.source))
            elif args.update is None:
                print(markdown_table())
            else:
                args.update.write_text(with_table(args.update.read_text(encoding="utf-8")))
            return 0
        if args.command == "verify":
            from model.verify.cli import cmd_verify

            return cmd_verify(args)
        return cmd_demo(args)
    except ValueError as exc:
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        raise  # the reader went away (e.g. `| head`): __main__ ends quietly
    except OSError as exc:
        print(f"{parser.prog} {args.command}: error: cannot write: {exc}", file=sys.stderr)
        return 2
    except ProtocolError as exc:
        print(
            f"{parser.prog} {args.command}: protocol error (please report): {exc}", file=sys.stderr
        )
        return 3

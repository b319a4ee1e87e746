"""Command line: ``python -m batch run | status | list``."""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path

from batch.runner import run_sweep
from batch.store import ResultStore
from batch.sweep import SHIPPED, load_sweep, parse_sweep, resolve_sweep, shipped_names
from model.io.cli import OneLineParser


def build_parser() -> OneLineParser:
    """The parser for every subcommand."""
    parser = OneLineParser(prog="python -m batch", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run a sweep, resuming whatever is already in --out")
    run.add_argument("sweep", help="a sweep file, or the name of a shipped sweep (see list)")
    run.add_argument("--out", required=True, type=Path, help="results folder")
    run.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local processes")
    where = run.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler")
    where.add_argument("--dask-local", type=int, metavar="N", help="start a LocalCluster of N")
    run.add_argument("--resume", action="store_true", help="continue a sweep in --out")
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    status = sub.add_parser("status", help="runs done, failed and left in a results folder")
    status.add_argument("out", type=Path)
    sub.add_parser("list", help="the shipped sweeps")
    return parser


def cmd_run(args: argparse.Namespace) -> int:
    """Run (or resume) a sweep."""
    if args.workers < 1:
        raise ValueError(f"--workers {args.workers}: expected a number >= 1")
    if args.dask_local is not None and args.dask_local < 1:
        raise ValueError(f"--dask-local {args.dask_local}: expected a number >= 1")
    sweep = load_sweep(resolve_sweep(args.sweep))
    store = ResultStore(args.out)
    store.check_compatible(sweep)
    if store.exists and not args.resume:
        print(f"{args.out} already holds part of this sweep: resuming", file=sys.stderr)
    outcome = run_sweep(
        sweep,
        args.out,
        workers=args.workers,
        scheduler=args.scheduler,
        dask_local=args.dask_local,
        progress=not args.no_progress,
    )
    print(
        f"{sweep.name}: {outcome.done} runs done, {outcome.failed} failed, "
        f"{outcome.skipped} already in {args.out}, of {outcome.total}; "
        f"{outcome.wall_time:.1f} s"
    )
    if outcome.interrupted:
        left = outcome.total - outcome.skipped - outcome.done - outcome.failed
        print(f"interrupted: what finished is kept; {left} runs left; rerun to resume")
        return 130
    return 1 if outcome.failed else 0


def cmd_status(args: argparse.Namespace) -> int:
    """Print done / failed / left."""
    store = ResultStore(args.out)
    if not store.exists:
        raise ValueError(f"{str(args.out)!r} is not a results folder (no sweep.toml)")
    sweep = parse_sweep((store.root / "sweep.toml").read_text(encoding="utf-8"), str(args.out))
    done, failed = store.written_keys()
    keys = {spec.key for spec in sweep.runs()}
    n_done, n_failed = len(done & keys), len(failed & keys)
    print(
        f"{args.out}: {n_done} done, {n_failed} failed, {len(keys) - n_done - n_failed} left, "
        f"of {len(keys)}"
    )
    return 0


def cmd_list(args: argparse.Namespace) -> int:
    """The shipped sweeps, with their size."""
    for name in shipped_names():
        sweep = load_sweep(SHIPPED / f"{name}.toml")
        print(f"{name:12} {len(sweep):6} runs  {sweep.description}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point; bad input is one line on stderr and exit 2."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return {"run": cmd_run, "status": cmd_status, "list": cmd_list}[args.command](args)
    except ValueError as exc:
        print(f"{parser.prog} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130

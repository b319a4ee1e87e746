"""``python -m analysis report DIR --out REPORT_DIR``."""

import argparse
import sys
from pathlib import Path


def main() -> int:
    """Write the report of a results folder."""
    parser = argparse.ArgumentParser(prog="python -m analysis")
    sub = parser.add_subparsers(dest="command", required=True)
    report = sub.add_parser("report", help="report.md, report.html and figures of a sweep")
    report.add_argument("results", type=Path, help="a results folder written by python -m batch")
    report.add_argument("--out", type=Path, required=True, help="folder for the report")
    args = parser.parse_args()
    from analysis.report import write_report

    try:
        path = write_report(args.results, args.out)
    except ValueError as exc:
        print(f"python -m analysis {args.command}: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path} and {path.with_suffix('.html')}")
    return 0


sys.exit(main())

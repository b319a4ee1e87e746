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
    figures = sub.add_parser("figures", help="the thesis's figures 4.1-4.3, the switches, a GIF")
    figures.add_argument("--out", type=Path, required=True, help="folder for the figures")
    args = parser.parse_args()
    try:
        if args.command == "figures":
            from analysis.figures import write_figures

            for path in write_figures(args.out):
                print(f"wrote {path}")
            return 0
        from analysis.report import write_report

        path = write_report(args.results, args.out)
    except (ValueError, OSError) as exc:
        print(f"python -m analysis {args.command}: error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path} and {path.with_suffix('.html')}")
    return 0


sys.exit(main())

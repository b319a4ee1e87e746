"""The default sweep on 1 and 2 workers: both wall times, the speed-up, identical results.

It takes about 7 minutes, so it runs only with --sweep; without it, the figures last
measured are printed, marked as such.

Run: .venv/bin/python -m benchmarks sweep_workers --sweep
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from batch import load_sweep, read_table, run_sweep

SWEEP_FILE = Path(__file__).resolve().parents[1] / "batch" / "sweeps" / "default.toml"

#: The last measurement (1,350 runs, 14 December 2026, with the generated row firings).
LAST_MEASURED = {"1 worker": 278.4, "2 workers": 132.3}


def timed(workers: int, out: str) -> float:
    """Wall seconds of the default sweep on this many local workers."""
    sweep = load_sweep(SWEEP_FILE)
    t0 = time.perf_counter()
    run_sweep(sweep, out, workers=workers, progress=False)
    return time.perf_counter() - t0


def main() -> None:
    """Run (with --sweep) or quote the default sweep's timings."""
    print("## the default sweep on 1 and 2 workers")
    if "--sweep" not in sys.argv[1:]:
        one, two = LAST_MEASURED["1 worker"], LAST_MEASURED["2 workers"]
        print(
            f"not rerun (give --sweep, ~7 min); last measured: "
            f"1 worker {one:.1f} s, 2 workers {two:.1f} s, speed-up {one / two:.2f}\n"
        )
        return
    with tempfile.TemporaryDirectory() as a, tempfile.TemporaryDirectory() as b:
        one = timed(1, a)
        two = timed(2, b)
        cols = ["run_key", "messages_total", "balance_maneuvers", "time_to_rest"]
        ra = read_table(a, "runs")[cols].sort_values("run_key").reset_index(drop=True)
        rb = read_table(b, "runs")[cols].sort_values("run_key").reset_index(drop=True)
        same = ra.equals(rb)
    print(f"1 worker : {one:8.1f} s")
    print(f"2 workers: {two:8.1f} s")
    print(f"speed-up : {one / two:8.2f}   identical results: {same}\n")


if __name__ == "__main__":
    main()

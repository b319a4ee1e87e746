"""The default sweep on 1 and 2 workers, and on 2 workers with the per-message engine: the
wall times, the speed-ups, identical results.

It takes about 2 minutes, so it runs only with --sweep; without it, the figures last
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
from batch.sweep import parse_sweep

SWEEP_FILE = Path(__file__).resolve().parents[1] / "batch" / "sweeps" / "default.toml"

#: The last measurement (378 runs, 21 December 2026, load average 0.7 to 0.8).
LAST_MEASURED = {"1 worker": 10.0, "2 workers": 8.0, "2 workers, engine messages": 25.0}


def timed(workers: int, out: str, engine: str = "compiled") -> float:
    """Wall seconds of the default sweep on this many local workers, with this engine."""
    sweep = load_sweep(SWEEP_FILE)
    if engine != "compiled":
        text = SWEEP_FILE.read_text()
        if 'engine = "compiled"' not in text:
            raise ValueError(f'{SWEEP_FILE.name}: no engine = "compiled" line to replace')
        text = text.replace('engine = "compiled"', f'engine = "{engine}"')
        sweep = parse_sweep(text, "sweep 'default.toml'")
    t0 = time.perf_counter()
    run_sweep(sweep, out, workers=workers, progress=False)
    return time.perf_counter() - t0


def main() -> None:
    """Run (with --sweep) or quote the default sweep's timings."""
    print("## the default sweep (engine compiled) on 1 and 2 workers, and engine messages")
    if "--sweep" not in sys.argv[1:]:
        one, two, ref = LAST_MEASURED.values()
        print(
            f"not rerun (give --sweep, ~2 min); last measured: 1 worker {one:.1f} s, "
            f"2 workers {two:.1f} s (speed-up {one / two:.2f}); engine messages on 2 workers "
            f"{ref:.1f} s ({ref / two:.1f}x the compiled engine's time)\n"
        )
        return
    cols = ["run_key", "messages_total", "balance_maneuvers", "time_to_rest"]
    with (
        tempfile.TemporaryDirectory() as a,
        tempfile.TemporaryDirectory() as b,
        tempfile.TemporaryDirectory() as c,
    ):
        one = timed(1, a)
        two = timed(2, b)
        ref = timed(2, c, engine="messages")
        tables = [
            read_table(d, "runs")[cols].sort_values("run_key").reset_index(drop=True)
            for d in (a, b, c)
        ]
    same = all(t.equals(tables[0]) for t in tables[1:])
    print(f"1 worker : {one:8.1f} s")
    print(f"2 workers: {two:8.1f} s   speed-up {one / two:.2f}")
    print(f"2 workers, engine messages: {ref:8.1f} s   ({ref / two:.1f}x)")
    print(f"identical results: {same}\n")


if __name__ == "__main__":
    main()

"""Wall time and peak memory (RSS) of single runs, each in a fresh process.

Cases: the one-sided wedge at n = 1,000 (whole run) and n = 10,000 (its first messages only,
as in message_rate); and n = 10,000 agents arriving at once (all of them exist from t = 0,
each with its pending request), run for its first messages. Peak RSS includes the imports
(Mesa, numpy, pandas: most of it, see the baseline, which runs nothing); the RSS before and
after the run shows what the run itself holds, and per agent it stays flat when memory is O(n).

Run: .venv/bin/python -m benchmarks memory   (or benchmarks/memory.py [--quick])
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import json, resource, sys, time
import psutil
sys.path.insert(0, {root!r})
from benchmarks.message_rate import all_at_once, one_sided_wedge, run_budget
kind, n, budget = {kind!r}, {n!r}, {budget!r}
start_rss = psutil.Process().memory_info().rss / 2**20
t0 = time.perf_counter()
if kind == "baseline":
    model = None
else:
    model = (one_sided_wedge if kind == "one-sided" else all_at_once)(n)
    run_budget(model, budget)
wall = time.perf_counter() - t0
print(json.dumps({{
    "wall": wall,
    "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "start_mb": start_rss,
    "end_mb": psutil.Process().memory_info().rss / 2**20,
    "messages": 0 if model is None else model.network.total,
    "agents": 0 if model is None else len(model.agents),
    "members": 0 if model is None else len(model.members),
}}))
"""


def measure(kind: str, n: int, budget: int | None) -> dict:
    """One case in a fresh interpreter: its wall time, peak RSS and what it did."""
    code = CHILD.format(root=str(ROOT), kind=kind, n=n, budget=budget)
    out = subprocess.run(
        [sys.executable, "-c", code], check=True, capture_output=True, text=True, cwd=ROOT
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    """Print wall time and peak RSS per case (``--quick``: smaller sizes)."""
    quick = "--quick" in sys.argv[1:]
    small, big = (100, 1_000) if quick else (1_000, 10_000)
    cases = [
        ("baseline (model imported, nothing run)", "baseline", 0, None),
        (f"one-sided wedge n={small:,}, whole run", "one-sided", small, None),
        (
            f"one-sided wedge n={big:,}, first {20_000 if quick else 300_000:,} msgs",
            "one-sided",
            big,
            20_000 if quick else 300_000,
        ),
        (
            f"all at once n={big:,}, first {2_000 if quick else 20_000:,} msgs",
            "all-at-once",
            big,
            2_000 if quick else 20_000,
        ),
    ]
    print("## wall time and peak RSS, one fresh process per case")
    for label, kind, n, budget in cases:
        r = measure(kind, n, budget)
        grew = r["end_mb"] - r["start_mb"]
        per_agent = f"{grew * 1024 / r['agents']:6.2f} KB/agent" if r["agents"] else ""
        print(
            f"{label:44} {r['wall']:8.2f} s  peak RSS {r['rss_mb']:7.1f} MB  "
            f"RSS {r['start_mb']:6.1f} -> {r['end_mb']:6.1f} MB over the run  "
            f"agents {r['agents']:>6,}  msgs {r['messages']:>10,}  {per_agent}"
        )
    print()


if __name__ == "__main__":
    main()

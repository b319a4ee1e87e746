"""Wall time and peak memory (RSS) of single runs, each in a fresh process.

Cases: the one-sided wedge at n = 1,000 (whole run) and n = 10,000 (its first messages only,
as in message_rate); and n = 10,000 agents arriving at once (all of them exist from t = 0,
each with its pending request), run for its first messages. The baseline is the same
process with the model imported and nothing run; memory grows O(n) when the per-agent
share stays flat from 10^3 to 10^4.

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
sys.path.insert(0, {root!r})
from benchmarks.message_rate import all_at_once, one_sided_wedge, run_budget
kind, n, budget = {kind!r}, {n!r}, {budget!r}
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
    base = None
    for label, kind, n, budget in cases:
        r = measure(kind, n, budget)
        base = r["rss_mb"] if base is None else base
        extra = r["rss_mb"] - base
        per_agent = f"{extra * 1024 / r['agents']:6.2f} KB/agent" if r["agents"] else ""
        print(
            f"{label:44} {r['wall']:8.2f} s  peak RSS {r['rss_mb']:7.1f} MB "
            f"(+{extra:6.1f} MB over baseline)  agents {r['agents']:>6,} "
            f"msgs {r['messages']:>10,}  {per_agent}"
        )
    print()


if __name__ == "__main__":
    main()

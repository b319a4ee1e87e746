"""Wall time, CPU time and peak RSS of one-at-a-time wedge assembly with the wave engine.

Each run is a fresh process, so peak RSS is per run; CPU time excludes the imports. The wave
engine at n = 10^3, 10^4, 10^5 with one-sided worst-case arrivals (``right_end``) and
``random`` ones, and the per-message engine at n = 10^3 for the ratio.

Run: .venv/bin/python benchmarks/wave_scale.py [N ...]
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SIZES = (1_000, 10_000, 100_000)
ARRIVALS = ("right_end", "random")


def one_run(n: int, arrival: str, engine: str) -> dict[str, float | int | str]:
    """Assemble n agents in a wedge, one join at a time; the figures of this process."""
    from model import FormationModel

    start, cpu = time.perf_counter(), time.process_time()
    model = FormationModel(
        n_agents=n,
        formation="wedge",
        arrival=arrival,
        arrival_interval=1.0,
        sequential=True,
        rng=0,
        engine=engine,
    )
    snap = model.run_to_rest()
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return {
        "n": n,
        "arrival": arrival,
        "engine": engine,
        "wall_s": wall,
        "cpu_s": cpu,
        "peak_rss_mb": usage.ru_maxrss / 1024,
        "messages": snap["metrics"]["messages_total"],
        "model_time": snap["time"],
        "mesa_steps": model.steps,
    }


def measure(n: int, arrival: str, engine: str) -> dict[str, float | int | str]:
    """One run in a fresh interpreter, so that its peak RSS is its own."""
    code = (
        "import json, sys; sys.path.insert(0, sys.argv[1]); "
        "from benchmarks.wave_scale import one_run; "
        "print(json.dumps(one_run(int(sys.argv[2]), sys.argv[3], sys.argv[4])))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(ROOT), str(n), arrival, engine],
        check=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(sizes: list[int] | None = None) -> None:
    """Print one row per run and the per-message / wave ratio at the smallest size."""
    if sizes is None:  # run by `python -m benchmarks`: sizes or --quick on the command line
        args = sys.argv[1:]
        sizes = [int(a) for a in args if a.isdigit()] or ([300, 1_000] if "--quick" in args else [])
    sizes = sizes if sizes else list(SIZES)
    runs = [(min(sizes), arrival, "messages") for arrival in ARRIVALS]
    runs += [(n, arrival, "waves") for n in sizes for arrival in ARRIVALS]
    print("| engine | arrival | n | wall s | cpu s | peak RSS MB | messages | Mesa steps |")
    print("|---|---|---|---|---|---|---|---|")
    rows = []
    for n, arrival, engine in runs:
        r = measure(n, arrival, engine)
        rows.append(r)
        print(
            f"| {engine} | {arrival} | {n:,} | {r['wall_s']:.2f} | {r['cpu_s']:.2f} | "
            f"{r['peak_rss_mb']:.0f} | {r['messages']:,} | {r['mesa_steps']:,} |",
            flush=True,
        )
    for arrival in ARRIVALS:
        pair = [r for r in rows if r["n"] == min(sizes) and r["arrival"] == arrival]
        by_engine = {r["engine"]: r for r in pair}
        if len(by_engine) == 2:
            same = by_engine["messages"]["messages"] == by_engine["waves"]["messages"]
            wall = by_engine["messages"]["wall_s"] / by_engine["waves"]["wall_s"]
            cpu = by_engine["messages"]["cpu_s"] / by_engine["waves"]["cpu_s"]
            print(
                f"n = {min(sizes):,} {arrival}: per-message / waves: wall {wall:.0f}x, "
                f"cpu {cpu:.0f}x; same message total: {same}"
            )


if __name__ == "__main__":
    main()

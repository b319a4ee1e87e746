"""Our sweep runner against mesa.batch_run on the same grid: both wall times and the ratio.

Run: .venv/bin/python benchmarks/batch_vs_mesa.py [--workers N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import mesa

from batch import parse_sweep, read_table, run_sweep
from model import FormationModel

GRID = {
    "n_agents": [8, 16, 32, 64],
    "formation": ["wedge", "line", "column"],
    "arrival": ["random", "leader"],
    "sequential": True,
    "arrival_interval": 1.0,
}
SEEDS = list(range(4))


def as_toml() -> str:
    """The same grid as a sweep file."""
    lines = [f"seeds = {SEEDS}", "[parameters]"]
    for key, value in GRID.items():
        text = str(value).replace("'", '"').replace("True", "true")
        lines.append(f"{key} = {text}")
    return "\n".join(lines)


def main() -> None:
    """Time both on the grid and print the figures."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--quick", action="store_true", help="one seed instead of four")
    args, _ = parser.parse_known_args()  # the flags of `python -m benchmarks` pass through
    workers = args.workers
    if args.quick:
        SEEDS[:] = SEEDS[:1]
    sweep = parse_sweep(as_toml())
    t0 = time.perf_counter()
    results = mesa.batch_run(
        FormationModel,
        parameters=GRID,
        rng=SEEDS,
        number_processes=workers,
        max_steps=10**7,
        display_progress=False,
    )
    mesa_time = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        run_sweep(sweep, out, workers=workers, progress=False)
        ours = time.perf_counter() - t0
        runs = read_table(out, "runs")
    same = sorted(r["messages_total"] for r in results) == sorted(runs["messages_total"])
    print(f"grid: {len(sweep)} runs, {workers} worker(s)")
    print(f"mesa.batch_run : {mesa_time:7.2f} s")
    print(f"batch runner   : {ours:7.2f} s  (Parquet, resumable, per-run errors)")
    print(f"ratio ours/mesa: {ours / mesa_time:7.2f}")
    print(f"same messages_total in every run: {same}")


if __name__ == "__main__":
    main()

"""The compiled engine (issue 18): cost per message against a bare heapq loop, large runs,
the first-run compile cost, and peak memory, each measured here.

- the one-sided wedge at n = 1,000, whole run: ns per message of engine "compiled", of
  engine "messages" back to back, and of a bare heapq no-op event (each scheduling the next)
  for the same number of events, all in this process;
- n = 10,000 concurrent arrivals (arrival_interval 1.0, random), every message delivered (in
  a fresh process);
- the first run in a fresh checkout (numba compiles the generated kernel, in a child process
  with an empty numba cache) against a run with the cache filled;
- peak memory (RSS) of the n = 10,000 run, in its fresh process, with the interpreter and
  imports alone (numba and the kernel loaded, nothing run) as the runtime's own share;
- with ``--huge``: one-at-a-time joins at n = 100,000 (the one-sided wedge, 6.25 * 10^9
  messages, every one delivered; about ten minutes), and the wave engine on the same run.

- with ``--against PATH``: this checkout against another one (a worktree of the commit
  before), back to back in fresh processes, alternating, each after a warm-up run: the
  wedge, concurrent n = 10,000 and the default sweep (8 runs each; with ``--quick`` 2, and
  small sizes but for the sweep).

Run: .venv/bin/python -m benchmarks compiled_engine   (or benchmarks/compiled_engine.py
[--quick] [--huge] [--against PATH])
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.message_rate import bare_heapq
from model import FormationModel

ROOT = Path(__file__).resolve().parents[1]


def one_sided_wedge(n: int, engine: str) -> FormationModel:
    """Joins one at a time, every newcomer at the right end: the most messages per join."""
    return FormationModel(
        n_agents=n, formation="wedge", arrival="right_end", arrival_interval=1.0,
        sequential=True, rng=0, engine=engine,
    )  # fmt: skip


def concurrent(n: int, engine: str) -> FormationModel:
    """Arrivals every time unit at random members, overlapping joins."""
    return FormationModel(
        n_agents=n, formation="wedge", arrival="random", arrival_interval=1.0, rng=0,
        engine=engine,
    )  # fmt: skip


def timed_run(model: FormationModel) -> float:
    """Seconds to run to rest."""
    t0 = time.perf_counter()
    model.run_to_rest()
    return time.perf_counter() - t0


def per_message(n: int, with_messages: bool) -> None:
    """The one-sided wedge, whole run, against the bare heapq loop for as many events."""
    timed_run(one_sided_wedge(50, "compiled"))  # (loads the cached kernel: not timed)
    rows = []
    engines = ("compiled",) * 3 + (("messages",) if with_messages else ())
    for engine in engines:  # (the compiled engine three times: the first run is often slower)
        model = one_sided_wedge(n, engine)
        seconds = timed_run(model)
        messages = model.network.total
        bare = bare_heapq(messages)  # right after, in the same process
        rows.append((engine, messages, seconds, bare))
    for engine, messages, seconds, bare in rows:
        print(
            f"one-sided wedge n={n:,} engine {engine:9} {messages:>9,} msgs {seconds:7.3f} s "
            f"{seconds / messages * 1e9:7.1f} ns/msg | heapq no-op event "
            f"{bare / messages * 1e9:6.1f} ns | ratio {seconds / bare:5.2f}"
        )
    if with_messages:
        fastest = min(seconds for engine, _, seconds, _ in rows if engine == "compiled")
        print(f"  compiled (fastest of 3) against messages: {rows[-1][2] / fastest:.1f}x faster")


def kernel_share(n: int) -> None:
    """Where the compiled run's time goes: the kernel calls against the Python around them."""
    model = one_sided_wedge(n, "compiled")
    kernel = model.engine.kernel
    spent = [0.0]

    def timed(*args: object) -> int:
        t0 = time.perf_counter()
        status = kernel(*args)
        spent[0] += time.perf_counter() - t0
        return status

    model.engine.kernel = timed
    seconds = timed_run(model)
    messages, calls = model.network.total, model.network.calls
    print(
        f"  of which kernel calls {spent[0]:.3f} s ({spent[0] / messages * 1e9:.1f} ns/msg, "
        f"{calls:,} calls), Python around them {seconds - spent[0]:.3f} s "
        f"({(seconds - spent[0]) / (n - 1) * 1e6:.0f} us per arrival)"
    )


CHILD = """
import json, resource, sys, time
sys.path.insert(0, {root!r})
t0 = time.perf_counter()
from benchmarks.compiled_engine import concurrent, one_sided_wedge
from model.engine.compiled.kernel import kernel_module
kernel_module()
imported = time.perf_counter() - t0
kind, n, engine, ahead = {kind!r}, {n!r}, {engine!r}, {ahead!r}
if {warm!r}:
    one_sided_wedge(50, engine).run_to_rest()  # (the kernel loaded from the cache: not timed)
t1 = time.perf_counter()
model = None
if kind != "baseline":
    model = (one_sided_wedge if kind == "one-sided" else concurrent)(n, engine)
    if ahead is not None:
        from model.engine.compiled.state import C_
        model.engine.state.C[C_["PREFETCH"]] = ahead
    model.run_to_rest()
print(json.dumps({{
    "imported": imported,
    "run": time.perf_counter() - t1,
    "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    "messages": 0 if model is None else model.network.total,
}}))
"""


def child(
    kind: str, n: int, cache_dir: str | None = None, engine: str = "compiled",
    ahead: int | None = None, root: Path = ROOT, warm: bool = False,
) -> dict:  # fmt: skip
    """One case in a fresh interpreter (optionally with its own numba cache folder, with the
    kernel asking ``ahead`` deliveries ahead for the rows it will read: 0, never; or in another
    checkout ``root``, with its own venv)."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    code = CHILD.format(root=str(root), kind=kind, n=n, engine=engine, ahead=ahead, warm=warm)
    python = root / ".venv" / "bin" / "python"
    out = subprocess.run(
        [str(python) if python.exists() else sys.executable, "-c", code],
        check=True, capture_output=True, text=True, cwd=root, env=env,
    )  # fmt: skip
    return json.loads(out.stdout.strip().splitlines()[-1])


SWEEP_CHILD = """
import json, sys, tempfile
sys.path.insert(0, {root!r})
from benchmarks.sweep_workers import timed
with tempfile.TemporaryDirectory() as folder:
    print(json.dumps({{"run": timed(2, folder + "/out")}}))
"""


def against(old: Path, reps: int, quick: bool) -> None:
    """This checkout against another (``--against PATH``, e.g. a worktree of the commit
    before), back to back: fresh processes, old and new alternating, the one-sided wedge at
    n = 1,000, concurrent n = 10,000 and the default sweep on 2 workers."""
    trees = {"old": old.resolve(), "new": ROOT}
    cases = [("one-sided", 200 if quick else 1_000), ("concurrent", 500 if quick else 10_000)]
    for kind, n in [*cases, ("sweep", 0)]:
        for rep in range(reps):
            for name in ("old", "new") if rep % 2 == 0 else ("new", "old"):
                if kind == "sweep":
                    code = SWEEP_CHILD.format(root=str(trees[name]))
                    env = {**os.environ, "PYTHONPATH": str(trees[name])}
                    out = subprocess.run(
                        [str(trees[name] / ".venv" / "bin" / "python"), "-c", code],
                        check=True, capture_output=True, text=True, cwd=trees[name], env=env,
                    )  # fmt: skip
                    seconds = json.loads(out.stdout.strip().splitlines()[-1])["run"]
                else:
                    seconds = child(kind, n, root=trees[name], warm=True)["run"]
                print(f"{kind} n={n:,} run {rep} {name}: {seconds:.3f} s", flush=True)


def first_run() -> None:
    """The compile a fresh checkout pays once, against a run with numba's cache filled."""
    with tempfile.TemporaryDirectory() as empty:
        cold = child("one-sided", 11, empty)
        warm = child("one-sided", 11, empty)
    print(
        f"first run (empty numba cache): {cold['imported'] + cold['run']:.1f} s, of which the "
        f"kernel's compilation; with the cache filled: {warm['imported'] + warm['run']:.2f} s"
    )


def large_and_memory(n: int) -> None:
    """Concurrent arrivals at n, every message delivered, in a fresh process: time and peak
    RSS; and the peak RSS of the interpreter and its imports alone (numba loaded)."""
    base = child("baseline", 0)
    got = child("concurrent", n)
    blind = child("concurrent", n, ahead=0)
    print(
        f"concurrent arrivals n={n:,} (interval 1.0, random), engine compiled: "
        f"{got['messages']:,} msgs in {got['run']:.1f} s "
        f"({got['run'] / got['messages'] * 1e9:.0f} ns/msg, whole run); without asking "
        f"ahead for the rows it reads (prefetch 0), right after: {blind['run']:.1f} s"
    )
    print(
        f"peak RSS at n={n:,}: {got['rss_mb']:.0f} MB, of which the interpreter and imports "
        f"(Mesa, numpy, pandas, scipy, numba, the kernel loaded) {base['rss_mb']:.0f} MB"
    )


def one_at_a_time(n: int) -> None:
    """The one-sided wedge at n, every message delivered, in a fresh process; and the wave
    engine (which computes each join's waves without sending their messages) on the same run."""
    got = child("one-sided", n)
    waves = child("one-sided", n, engine="waves")
    print(
        f"one at a time n={n:,} (one-sided wedge), engine compiled: {got['messages']:,} msgs "
        f"in {got['run']:.1f} s ({got['run'] / 60:.1f} min, "
        f"{got['run'] / got['messages'] * 1e9:.1f} ns/msg), peak RSS {got['rss_mb']:.0f} MB; "
        f"engine waves: {waves['run']:.1f} s"
    )


def main() -> None:
    """Print every figure (``--quick``: small sizes, a smoke check of this module; ``--huge``:
    also one at a time at n = 100,000, about ten minutes)."""
    quick = "--quick" in sys.argv[1:]
    if "--against" in sys.argv[1:]:
        against(Path(sys.argv[sys.argv.index("--against") + 1]), 2 if quick else 8, quick)
        return
    per_message(200 if quick else 1_000, with_messages=True)
    kernel_share(200 if quick else 1_000)
    large_and_memory(500 if quick else 10_000)
    first_run()
    if "--huge" in sys.argv[1:]:
        one_at_a_time(2_000 if quick else 100_000)


if __name__ == "__main__":
    main()

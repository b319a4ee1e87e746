"""Running a sweep: in this process, on local worker processes, or on a Dask cluster."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Any

from tqdm import tqdm

from batch.execute import run_one
from batch.store import ResultStore
from batch.sweep import RunSpec, Sweep

FLUSH_SECONDS = 1.0
FLUSH_RUNS = 64


@dataclass
class Outcome:
    """What a sweep run did."""

    total: int
    skipped: int
    done: int
    failed: int
    interrupted: bool
    wall_time: float


def _local(specs: Iterable[RunSpec], workers: int) -> Iterator[dict[str, Any]]:
    """Results as they finish, from a pool of worker processes (or this one, for 1)."""
    if workers <= 1:
        for spec in specs:
            yield run_one(spec)
        return
    context = multiprocessing.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        yield from _windowed(specs, lambda s: pool.submit(run_one, s), workers * 4, cf.wait)


def _windowed(
    specs: Iterable[RunSpec], submit: Callable, window: int, wait: Callable
) -> Iterator[dict[str, Any]]:
    """Keep at most `window` runs in flight, so memory stays flat however long the sweep."""
    pending: set = set()
    it = iter(specs)
    try:
        for spec in it:
            pending.add(submit(spec))
            if len(pending) >= window:
                finished, pending = _wait_some(pending, wait)
                for future in finished:
                    yield future.result()
        while pending:
            finished, pending = _wait_some(pending, wait)
            for future in finished:
                yield future.result()
    finally:
        for future in pending:
            future.cancel()


def _wait_some(pending: set, wait: Callable) -> tuple[set, set]:
    done, not_done = wait(pending, return_when="FIRST_COMPLETED")
    return set(done), set(not_done)


def _dask(
    specs: Iterable[RunSpec], scheduler: str | None, local_workers: int | None
) -> Iterator[dict[str, Any]]:
    """Results from a Dask cluster: an existing one, or a LocalCluster started here."""
    from distributed import Client, LocalCluster, wait

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=local_workers or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    else:
        client = Client(scheduler, timeout=30)
    try:
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        yield from _windowed(
            specs, lambda s: client.submit(run_one, s, pure=False), workers * 4, wait
        )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_sweep(
    sweep: Sweep,
    out: str,
    workers: int = 1,
    scheduler: str | None = None,
    dask_local: int | None = None,
    progress: bool = True,
) -> Outcome:
    """Run every run of the sweep not yet in `out`, streaming results there as they finish."""
    started = time.perf_counter()
    store = ResultStore(out)
    store.prepare(sweep)
    done_keys, failed_keys = store.written_keys()
    written = done_keys | failed_keys
    total = len(sweep)
    todo_count = sum(1 for spec in sweep.runs() if spec.key not in written)
    todo = (spec for spec in sweep.runs() if spec.key not in written)
    if scheduler is not None or dask_local is not None:
        results = _dask(todo, scheduler, dask_local)
    else:
        results = _local(todo, workers)
    outcome = Outcome(total, total - todo_count, 0, 0, False, 0.0)
    buffer: list[dict[str, Any]] = []
    last_flush = time.perf_counter()
    bar = tqdm(total=todo_count, disable=not progress, unit="run", dynamic_ncols=True)
    try:
        for result in results:
            buffer.append(result)
            if "error" in result:
                outcome.failed += 1
            else:
                outcome.done += 1
            bar.update(1)
            bar.set_postfix(failed=outcome.failed, refresh=False)
            if len(buffer) >= FLUSH_RUNS or time.perf_counter() - last_flush > FLUSH_SECONDS:
                store.write_chunk(buffer)
                buffer = []
                last_flush = time.perf_counter()
    except KeyboardInterrupt:
        outcome.interrupted = True
    finally:
        store.write_chunk(buffer)
        bar.close()
        close = getattr(results, "close", None)
        if close is not None:
            close()
    outcome.wall_time = time.perf_counter() - started
    return outcome

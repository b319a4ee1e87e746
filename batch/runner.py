"""Running a sweep: in this process, on local worker processes, or on a Dask cluster."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import socket
import time
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

from batch.execute import run_one
from batch.progress import Progress
from batch.store import ResultStore
from batch.sweep import RunSpec, Sweep

FLUSH_SECONDS = 1.0
FLUSH_RUNS = 64
CONNECT_SECONDS = 5.0  # how long a --scheduler may take to answer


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


@contextmanager
def _backend(
    workers: int, scheduler: str | None, dask_local: int | None
) -> Iterator[Callable[[Iterable[RunSpec]], Iterator[dict[str, Any]]]]:
    """Where the runs go: local processes, a Dask LocalCluster, or a scheduler that answered."""
    if scheduler is None and dask_local is None:
        yield lambda specs: _local(specs, workers)
        return
    from distributed import Client, LocalCluster, wait

    cluster = None
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=dask_local or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
        )
        client = Client(cluster)
    else:
        client = _connect(scheduler)
    try:
        window = 4 * max(1, len(client.scheduler_info().get("workers", {})))
        yield lambda specs: _windowed(
            specs, lambda s: client.submit(run_one, s, pure=False), window, wait
        )
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def _connect(address: str) -> Any:
    """A Dask client of the scheduler at address; ValueError saying why if there is none."""
    from distributed import Client
    from distributed.comm import parse_address, parse_host_port

    where = f"scheduler {address!r}"
    try:
        scheme, location = parse_address(address, strict=False)
        if scheme in ("tcp", "tls"):  # a refused port or an unknown host fails at once
            host, port = parse_host_port(location)
            socket.create_connection((host, port), timeout=CONNECT_SECONDS).close()
    except (ValueError, TypeError, OverflowError) as exc:
        raise ValueError(f"{where}: {exc}; expected an address like tcp://host:8786") from None
    except OSError as exc:
        reason = exc.strerror or str(exc) or type(exc).__name__
        raise ValueError(f"{where}: cannot connect ({reason})") from None
    try:
        return Client(address, timeout=CONNECT_SECONDS)
    except OSError:
        raise ValueError(
            f"{where}: no Dask scheduler answered within {CONNECT_SECONDS:g} s"
        ) from None
    except Exception:  # something answered, in another protocol
        raise ValueError(f"{where}: what answered there is not a Dask scheduler") from None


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
    store.check_compatible(sweep)
    with _backend(workers, scheduler, dask_local) as backend:  # connected before any write
        store.prepare(sweep)
        done_keys, failed_keys = store.written_keys()
        written = done_keys | failed_keys
        todo = [spec for spec in sweep.runs() if spec.key not in written]
        outcome = Outcome(len(sweep), len(sweep) - len(todo), 0, 0, False, 0.0)
        results = backend(todo)
        bar = Progress(todo, disable=not progress)
        buffer: list[dict[str, Any]] = []
        last_flush = time.perf_counter()
        try:
            for result in results:
                buffer.append(result)
                failed = "error" in result
                outcome.failed += failed
                outcome.done += not failed
                bar.advance(result["key"], failed)
                if len(buffer) >= FLUSH_RUNS or time.perf_counter() - last_flush > FLUSH_SECONDS:
                    store.write_chunk(buffer)
                    buffer = []
                    last_flush = time.perf_counter()
        except KeyboardInterrupt:
            outcome.interrupted = True
        finally:
            store.write_chunk(buffer)
            bar.close()
            results.close()
    outcome.wall_time = time.perf_counter() - started
    return outcome

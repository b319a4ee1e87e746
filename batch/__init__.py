"""Sweeps of the formation model: declared in TOML, run locally or on Dask, stored as Parquet."""

from batch.runner import Outcome, run_sweep
from batch.store import ResultStore, read_table
from batch.sweep import RunSpec, Sweep, load_sweep, parse_sweep, run_key

__all__ = [
    "Outcome",
    "ResultStore",
    "RunSpec",
    "Sweep",
    "load_sweep",
    "parse_sweep",
    "read_table",
    "run_key",
    "run_sweep",
]

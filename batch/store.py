"""A results folder: Parquet parts written atomically, each committed by a small manifest.

```
DIR/sweep.toml                 the sweep, copied in
DIR/.gitignore                 "*": git leaves a results folder out wherever it is
DIR/runs/part-000001.parquet   one row per run (parameters, seed, run_key, metrics, wall time)
DIR/joins/part-000001.parquet  one row per join, keyed by run_key
DIR/errors/part-000001.parquet one row per failed run (run_key, parameters, traceback)
DIR/chunks/part-000001.json    the manifest that commits part 1: the run keys it holds
```

Every file is written under a temporary name and renamed into place; the manifest is written
last, so a part without one (a kill in between) is ignored and removed on the next start. A
kill -9 therefore loses at most the runs not yet written.
"""

from __future__ import annotations

import json
import os
import tempfile
import tomllib
from pathlib import Path
from typing import Any

import pandas as pd

from batch.sweep import Sweep

TABLES = ("runs", "joins", "errors")
FLOAT_COLUMNS = (
    "time_to_rest",
    "shape_error_max",
    "shape_error_mean",
    "wall_time",
    "heal_time",
    "heal_time_max",
    "fault_time",
)


def _atomic_write(path: Path, write) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


class ResultStore:
    """Reads and appends the results of one sweep in one folder."""

    def __init__(self, root: str | Path) -> None:
        self.root = Path(root)

    @property
    def exists(self) -> bool:
        """True if the folder holds a sweep's results."""
        return (self.root / "sweep.toml").is_file()

    def check_compatible(self, sweep: Sweep) -> None:
        """ValueError if the folder holds the results of another sweep (or is not a folder)."""
        if self.root.exists() and not self.root.is_dir():
            raise ValueError(f"--out {str(self.root)!r} is a file, not a folder")
        if self.root.is_dir() and not self.exists and any(self.root.iterdir()):
            raise ValueError(
                f"--out {str(self.root)!r} is a folder with other files; use an empty or new one"
            )
        if self.exists:
            old = tomllib.loads((self.root / "sweep.toml").read_text(encoding="utf-8"))
            if old != tomllib.loads(sweep.source):
                raise ValueError(
                    f"--out {str(self.root)!r} holds the results of a different sweep; "
                    "use a new folder (results are never overwritten)"
                )

    def prepare(self, sweep: Sweep) -> None:
        """Create the folder and copy the sweep in; drop parts no manifest commits."""
        self.check_compatible(sweep)
        self.root.mkdir(parents=True, exist_ok=True)
        if not self.exists:  # first, so that a folder with anything in it is a results folder
            _atomic_write(self.root / "sweep.toml", lambda p: Path(p).write_text(sweep.source))
        ignore = self.root / ".gitignore"
        if not ignore.exists():
            ignore.write_text("# a results folder (python -m batch run): git leaves it out\n*\n")
        for name in (*TABLES, "chunks"):
            (self.root / name).mkdir(exist_ok=True)
        committed = {p.stem for p in (self.root / "chunks").glob("part-*.json")}
        for table in TABLES:
            for part in (self.root / table).glob("part-*.parquet"):
                if part.stem not in committed:
                    part.unlink()

    def manifests(self) -> list[dict[str, Any]]:
        """Every committed chunk's manifest, in order."""
        out = []
        for path in sorted((self.root / "chunks").glob("part-*.json")):
            out.append(json.loads(path.read_text(encoding="utf-8")))
        return out

    def written_keys(self) -> tuple[set[str], set[str]]:
        """The run keys already done and already failed."""
        done: set[str] = set()
        failed: set[str] = set()
        for manifest in self.manifests():
            done.update(manifest["done"])
            failed.update(manifest["failed"])
        return done, failed

    def write_chunk(self, results: list[dict[str, Any]]) -> None:
        """Write finished runs as one committed chunk."""
        if not results:
            return
        existing = [int(p.stem.split("-")[1]) for p in (self.root / "chunks").glob("part-*.json")]
        stem = f"part-{max(existing, default=0) + 1:06d}"
        tables = {
            "runs": [r["run"] for r in results if "run" in r],
            "joins": [j for r in results if "run" in r for j in r["joins"]],
            "errors": [r["error"] for r in results if "error" in r],
        }
        for table, rows in tables.items():
            if not rows:
                continue
            frame = pd.DataFrame(rows)
            for column in FLOAT_COLUMNS:
                if column in frame:
                    frame[column] = pd.to_numeric(frame[column], errors="coerce").astype(float)
            path = self.root / table / f"{stem}.parquet"
            _atomic_write(path, lambda p, f=frame: f.to_parquet(p, index=False))
        manifest = {
            "done": [r["key"] for r in results if "run" in r],
            "failed": [r["key"] for r in results if "error" in r],
        }
        _atomic_write(
            self.root / "chunks" / f"{stem}.json",
            lambda p: Path(p).write_text(json.dumps(manifest)),
        )


def read_table(root: str | Path, table: str) -> pd.DataFrame:
    """One table (runs, joins or errors) of a results folder, every committed part."""
    if table not in TABLES:
        raise ValueError(f"table {table!r}: expected one of {', '.join(TABLES)}")
    store = ResultStore(root)
    if not store.exists:
        raise ValueError(f"{str(root)!r} is not a results folder (no sweep.toml)")
    committed = {p.stem for p in (store.root / "chunks").glob("part-*.json")}
    parts = [
        pd.read_parquet(p)
        for p in sorted((store.root / table).glob("part-*.parquet"))
        if p.stem in committed
    ]
    if not parts:
        return pd.DataFrame()
    return pd.concat(parts, ignore_index=True)

"""Finding the results folder a user named (``FORMATION_RESULTS``), as they typed it: from the
directory they launched in, then the repository root."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

#: Set by scripts/notebooks to the directory it was started from (it then moves to the root).
LAUNCH_DIR = "FORMATION_LAUNCH_DIR"
ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Located:
    """A results folder and how it was found."""

    path: Path
    typed: str
    base: str  # "as given", "the launch directory ...", "the repository root ..."

    def __str__(self) -> str:
        return f"results: {self.path} (FORMATION_RESULTS={self.typed!r}, {self.base})"


def is_results(path: Path) -> bool:
    """Whether path is a results folder written by python -m batch."""
    return (path / "sweep.toml").is_file()


def bases(environ: dict[str, str] | os._Environ | None = None) -> list[tuple[str, Path]]:
    """Where a relative path is looked up, in order, with a name for each."""
    environ = os.environ if environ is None else environ
    found: list[tuple[str, Path]] = []
    for name, value in (
        ("the launch directory", environ.get(LAUNCH_DIR)),
        ("the directory Jupyter was started in", environ.get("PWD")),
        ("the working directory", os.getcwd()),
        ("the repository root", str(ROOT)),
    ):
        if value and Path(value).is_dir():
            path = Path(value).resolve()
            if all(path != p for _, p in found):
                found.append((name, path))
    return found


def locate(typed: str, environ: dict[str, str] | os._Environ | None = None) -> Located:
    """The results folder FORMATION_RESULTS names; ValueError naming every place looked at."""
    given = Path(typed).expanduser()
    if given.is_absolute():
        if is_results(given):
            return Located(given, typed, "as given")
        raise ValueError(f"FORMATION_RESULTS={typed!r}: not a results folder (no sweep.toml)")
    looked = []
    for name, base in bases(environ):
        candidate = base / given
        if is_results(candidate):
            return Located(candidate, typed, f"from {name} {base}")
        looked.append(str(candidate))
    raise ValueError(
        f"FORMATION_RESULTS={typed!r}: not a results folder (no sweep.toml) at " + ", ".join(looked)
    )

"""The generated kernel module, written to a file (numba caches only file-backed code) and loaded.

The file's name carries a hash of its text, so a changed rule table, kernel form or helper
gives a new file, compiled once and cached by numba (``cache=True``) next to it; only the first
run in a fresh checkout pays the compilation.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import sys
import tempfile
from functools import cache
from pathlib import Path
from types import ModuleType

from model.engine.compiled.generate import kernel_module_source, source_digest

BUILD = Path(__file__).with_name("_build")


def _writable_build_dir() -> Path:
    """The package's _build folder, or one in the temporary folder when that is read-only."""
    for folder in (BUILD, Path(tempfile.gettempdir()) / "formation-compiled-kernel"):
        try:
            folder.mkdir(parents=True, exist_ok=True)
            probe = folder / f".probe-{os.getpid()}"
            probe.write_text("")
            probe.unlink()
            return folder
        except OSError:
            continue
    raise OSError("the compiled engine found no writable folder for its generated kernel")


def kernel_path() -> Path:
    """Where the generated module lives (written if missing or different)."""
    source = kernel_module_source()
    path = _writable_build_dir() / f"rules_kernel_{source_digest()}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source)
        os.replace(tmp, path)  # (atomic: parallel workers may write it at once)
        _drop_stale(path)
    return path


def _drop_stale(current: Path) -> None:
    """Remove the kernels of other table versions and their numba caches (best effort)."""
    stale = [p for p in current.parent.glob("rules_kernel_*.py") if p != current]
    caches = current.parent / "__pycache__"
    for old in stale:
        for path in [old, *caches.glob(f"{old.stem}.*")]:
            with contextlib.suppress(OSError):
                path.unlink()


@cache
def kernel_module() -> ModuleType:
    """The generated module, imported (numba compiles it at the first call, then caches it)."""
    path = kernel_path()
    name = f"model_engine_compiled_{path.stem}"
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module

"""Run every benchmark module here that defines main(), in name order, and print its figures.

Run: .venv/bin/python -m benchmarks [--quick] [--sweep] [NAME ...]
  --quick  smaller sizes (a smoke check of the benchmarks themselves, seconds)
  --sweep  also (re)run the default sweep on 1 and 2 workers (about 7 minutes)
  --huge   also the compiled engine at n = 100,000, one join at a time (about 10 minutes)
  NAME     only these modules (e.g. message_rate memory)
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import time
from pathlib import Path

FLAGS = ("--quick", "--sweep", "--huge")


def modules() -> list[str]:
    """The benchmark modules, in name order."""
    here = Path(__file__).parent
    return sorted(m.name for m in pkgutil.iter_modules([str(here)]) if not m.name.startswith("_"))


def main() -> None:
    """Run the chosen benchmarks, passing the flags on."""
    args = sys.argv[1:]
    flags = [a for a in args if a in FLAGS]
    names = [a for a in args if a not in FLAGS]
    known = modules()
    for arg in names:
        if arg.startswith("-") or arg not in known:
            print(
                f"benchmarks: {arg!r} is not a benchmark or flag; expected "
                f"{', '.join(FLAGS)} or one of {', '.join(known)}",
                file=sys.stderr,
            )
            sys.exit(2)
    t0 = time.perf_counter()
    for name in names or known:
        module = importlib.import_module(f"benchmarks.{name}")
        if not callable(getattr(module, "main", None)):
            continue
        print(f"# benchmarks/{name}.py", flush=True)
        sys.argv = [f"benchmarks/{name}.py", *flags]
        start = time.perf_counter()
        module.main()
        print(f"({name}: {time.perf_counter() - start:.1f} s)\n", flush=True)
    print(f"all benchmarks: {time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()

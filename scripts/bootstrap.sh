#!/usr/bin/env bash
# Find a Python >= 3.12, create the project's .venv and install the pinned dependencies.
# Source it (it sets PY to the venv's python) or run it (it prints that path).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

_is_new_enough() {
    "$1" -c 'import sys; sys.exit(0 if sys.version_info >= (3, 12) else 1)' >/dev/null 2>&1
}

find_python() {
    local cand
    for cand in "${PYTHON:-}" python3.12 python3.13 python3.14 python3 python; do
        [ -n "$cand" ] || continue
        if command -v "$cand" >/dev/null 2>&1 && _is_new_enough "$cand"; then
            command -v "$cand"
            return 0
        fi
    done
    # pyenv keeps interpreters whose shims only answer with PYENV_VERSION set.
    local root="${PYENV_ROOT:-$HOME/.pyenv}"
    if command -v pyenv >/dev/null 2>&1; then root="$(pyenv root)"; fi
    # The pinned set was resolved on 3.12: prefer it, then any newer 3.x.
    for cand in $(ls -d "$root"/versions/3.12* 2>/dev/null | sort -rV) \
        $(ls -d "$root"/versions/3.* 2>/dev/null | sort -rV); do
        if [ -x "$cand/bin/python3" ] && _is_new_enough "$cand/bin/python3"; then
            echo "$cand/bin/python3"
            return 0
        fi
    done
    return 1
}

if [ ! -x "$ROOT/.venv/bin/python" ] || ! _is_new_enough "$ROOT/.venv/bin/python"; then
    if ! BASE="$(find_python)"; then
        echo "bootstrap: no Python >= 3.12 found (looked at \$PYTHON, python3.12+, python3, and pyenv's versions)." >&2
        echo "bootstrap: install one (e.g. 'pyenv install 3.12') or set PYTHON=/path/to/python3.12." >&2
        exit 1
    fi
    echo "bootstrap: creating .venv with $BASE" >&2
    rm -rf "$ROOT/.venv"
    "$BASE" -m venv "$ROOT/.venv"
fi

PY="$ROOT/.venv/bin/python"
STAMP="$ROOT/.venv/.installed"
WANT="$(cat "$ROOT/requirements.lock" "$ROOT/pyproject.toml" | sha256sum | cut -d' ' -f1)"
if [ "$(cat "$STAMP" 2>/dev/null)" != "$WANT" ]; then
    echo "bootstrap: installing pinned dependencies into .venv" >&2
    "$PY" -m pip install --quiet --disable-pip-version-check -r "$ROOT/requirements.lock"
    # Put the project on the venv's path (what an editable install does, without setuptools).
    "$PY" -c 'import sys, sysconfig, pathlib; pathlib.Path(sysconfig.get_paths()["purelib"], "formation_swarm.pth").write_text(sys.argv[1] + "\n")' "$ROOT"
    echo "$WANT" > "$STAMP"
fi
export PY

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    echo "$PY"
fi

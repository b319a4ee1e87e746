"""model/'s layers hold (io, model.py, modes, engine, protocol, world) and their check bites."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT = Path(sys.executable).with_name("lint-imports")


def lint(root: Path) -> subprocess.CompletedProcess[str]:
    """Run import-linter on the `model` package found under root, with the project's contract."""
    return subprocess.run(
        [str(LINT), "--config", str(root / "pyproject.toml"), "--no-cache"],
        cwd=root,
        env={"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin"},
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture
def copy(tmp_path: Path) -> Path:
    """A copy of the package and its contract, free to be broken."""
    skip = shutil.ignore_patterns("__pycache__")
    shutil.copytree(ROOT / "model", tmp_path / "model", ignore=skip)
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_the_layers_contract_is_kept():
    result = lint(ROOT)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "1 kept, 0 broken" in result.stdout


@pytest.mark.parametrize(
    ("module", "edge"),
    [
        ("world/geometry.py", "import model.protocol.agents"),  # a lower layer reaching up
        ("protocol/rules.py", "import model.engine.network"),
        ("engine/network.py", "from model import model as _model"),
    ],
)
def test_a_back_edge_breaks_the_contract(copy: Path, module: str, edge: str):
    path = copy / "model" / module
    path.write_text(path.read_text() + f"\n{edge}  # noqa\n")
    result = lint(copy)
    assert result.returncode != 0
    assert "BROKEN" in result.stdout
    importer = "model." + module.removesuffix(".py").replace("/", ".")
    assert importer in result.stdout, result.stdout


# --- components talk through public names ----------------------------------------------------
#: The two modules that may touch private names: the assembler, and Mesa's own, in one place.
PRIVATE_ALLOWED = {"model/model.py", "model/engine/mesa_compat.py"}


def private_reads(source: str) -> list[str]:
    """Every ``x._name`` where x is not self or cls (Enum ``_sunder_`` names are public API)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Attribute) or not node.attr.startswith("_"):
            continue
        if node.attr.startswith("__") or (node.attr.endswith("_") and len(node.attr) > 2):
            continue
        if isinstance(node.value, ast.Name) and node.value.id in ("self", "cls"):
            continue
        found.append(f"{node.lineno}: {ast.unparse(node)}")
    return found


def test_no_module_but_the_assembler_reads_another_component_s_private_state():
    offenders = {
        str(path.relative_to(ROOT)): reads
        for path in sorted((ROOT / "model").rglob("*.py"))
        if str(path.relative_to(ROOT)) not in PRIVATE_ALLOWED
        and (reads := private_reads(path.read_text()))
    }
    assert offenders == {}


def test_the_private_state_check_bites():
    assert private_reads("model._motion_end = 1\nself._ok = 2\nx.F._value_\n") == [
        "1: model._motion_end"
    ]

"""The notebooks as a user meets them: executed as Jupyter runs them (the kernel in the notebook's
folder), each draws every figure it is meant to, finds FORMATION_RESULTS as the README types it,
and prints the report's verdict; importing the library leaves the plotting backend alone."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from helpers import TINY_SWEEP
from nbclient import NotebookClient

import analysis.locate
from analysis.load import load
from analysis.locate import locate
from analysis.tables import compute
from analysis.verdict import verdict
from batch import parse_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = {p.name: p for p in sorted((ROOT / "notebooks").glob("*.ipynb"))}


def execute(path: Path, **env: str | None) -> nbformat.NotebookNode:
    """Run a notebook top to bottom with the kernel in its own folder, as Jupyter does; env
    entries are set (or, with None, removed) in the kernel's environment."""
    nb = nbformat.read(path, as_version=4)
    kernel_env = dict(os.environ)
    kernel_env.pop("FORMATION_RESULTS", None)
    kernel_env.pop(analysis.locate.LAUNCH_DIR, None)
    for key, value in env.items():
        if value is None:
            kernel_env.pop(key, None)
        else:
            kernel_env[key] = value
    client = NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(path.parent)}}
    )
    client.execute(env=kernel_env)
    return nb


def problems(nb: nbformat.NotebookNode) -> list[str]:
    """What a user would find wrong in an executed notebook: errors, or fewer images than the
    figures it is meant to show (its metadata says how many)."""
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    found = []
    for o in outputs:
        if o.output_type == "error":
            found.append(f"error output: {o.ename}: {o.evalue}")
    images = sum("image/png" in o.get("data", {}) for o in outputs)
    expected = nb.metadata["formation"]["figures"]
    if images != expected:
        found.append(f"drew {images} of its {expected} figures")
    return found


def printed(nb: nbformat.NotebookNode) -> str:
    return "".join(
        o.get("text", "")
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.output_type == "stream"
    )


@pytest.fixture(scope="module")
def launch_dir(tmp_path_factory):
    """A directory a user launched Jupyter in, holding out/default (a tiny sweep's results)."""
    where = tmp_path_factory.mktemp("launch")
    run_sweep(parse_sweep(TINY_SWEEP), where / "out" / "default", workers=2, progress=False)
    return where


def test_there_are_the_two_notebooks_committed_without_outputs_and_declaring_their_figures():
    assert set(NOTEBOOKS) == {"complexity.ipynb", "balance_and_leaders.ipynb"}
    for path in NOTEBOOKS.values():
        nb = nbformat.read(path, as_version=4)
        assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code")
        assert nb.metadata["formation"]["figures"] >= 2


@pytest.mark.parametrize("name", sorted(NOTEBOOKS))
def test_notebook_on_its_own_small_sweep_draws_every_figure(name):
    nb = execute(NOTEBOOKS[name])
    assert problems(nb) == []
    assert "FORMATION_RESULTS is not set: a small sweep into" in printed(nb)


def test_formation_results_as_the_readme_types_it_and_the_reports_verdict(launch_dir):
    # FORMATION_RESULTS=out/default, typed in the directory Jupyter was started from, while the
    # kernel runs in notebooks/
    nb = execute(
        NOTEBOOKS["complexity.ipynb"], FORMATION_RESULTS="out/default", PWD=str(launch_dir)
    )
    assert problems(nb) == []
    text = printed(nb)
    folder = launch_dir / "out" / "default"
    assert f"results: {folder} (FORMATION_RESULTS='out/default', from " in text
    assert "not a results folder" not in text
    for line in verdict(compute(load(folder))).lines():
        assert line in text


def test_the_checker_fails_a_notebook_whose_backend_is_forced_to_agg(launch_dir):
    nb = execute(
        NOTEBOOKS["balance_and_leaders.ipynb"],
        FORMATION_RESULTS=str(launch_dir / "out" / "default"),
        MPLBACKEND="Agg",
    )
    assert problems(nb) == ["drew 0 of its 2 figures"]


def test_formation_results_is_read_from_the_launch_directory_then_the_repository_root(
    tmp_path, monkeypatch
):
    root = tmp_path / "root"
    (root / "out" / "default").mkdir(parents=True)
    (root / "out" / "default" / "sweep.toml").write_text("")
    launched = tmp_path / "elsewhere"
    launched.mkdir()
    monkeypatch.setattr(analysis.locate, "ROOT", root)
    monkeypatch.chdir(tmp_path)
    found = locate("out/default", {"PWD": str(launched)})
    assert found.path == root / "out" / "default"
    assert "from the repository root" in str(found)
    (launched / "out" / "default").mkdir(parents=True)
    (launched / "out" / "default" / "sweep.toml").write_text("")
    found = locate("out/default", {"PWD": str(launched)})
    assert found.path == launched / "out" / "default"
    assert "the directory Jupyter was started in" in str(found)
    found = locate("out/default", {"PWD": str(root), analysis.locate.LAUNCH_DIR: str(launched)})
    assert found.path == launched / "out" / "default"
    with pytest.raises(ValueError, match=r"FORMATION_RESULTS='nowhere': not a results folder"):
        locate("nowhere", {"PWD": str(launched)})


@pytest.mark.parametrize("module", ["analysis.report", "analysis.figures", "model.io.draw"])
def test_importing_the_library_leaves_the_plotting_backend_alone(module):
    code = (
        "import sys, matplotlib\n"
        "matplotlib.use('svg')\n"
        f"import {module}\n"
        "print(matplotlib.get_backend(), 'matplotlib.pyplot' in sys.modules)\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert proc.stdout.split() == ["svg", "False"]

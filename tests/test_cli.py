"""The command line as a user runs it: ``python -m model run ...`` and ``python -m model demo``
in a subprocess. Good input prints a report and writes what was asked; bad input exits 2 with
one line on stderr, no traceback, and writes nothing."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from helpers import EXAMPLE_SCENARIO, run_cli

from model.world import invariants

ROOT = Path(__file__).resolve().parents[1]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def files_under(folder: Path) -> set[Path]:
    """Every file below a folder."""
    return {p for p in folder.rglob("*") if p.is_file()}


# --- good input --------------------------------------------------------------------------


def test_run_json_prints_exactly_the_snapshot():
    result = run_cli("run", "--agents", "7", "--json")
    assert result.returncode == 0, result.stderr
    snapshot = json.loads(result.stdout)  # fails on anything but one JSON document
    assert isinstance(snapshot, dict)
    assert result.stdout.strip().count("\n") == 0, "one JSON object on one line"
    assert snapshot["schema"] == 1
    assert len(snapshot["agents"]) == 7
    assert snapshot["at_rest"] is True
    assert invariants.violations(snapshot) == []


def test_run_with_switch_reports_the_new_shape_and_valid_invariants():
    result = run_cli("run", "--agents", "5", "--formation", "line", "--switch", "column@100")
    assert result.returncode == 0, result.stderr
    assert "column" in result.stdout.splitlines()[0]
    assert "all hold" in result.stdout


def test_run_scenario_file(tmp_path):
    scenario = tmp_path / "example.json"
    scenario.write_text(json.dumps(EXAMPLE_SCENARIO), encoding="utf-8")
    result = run_cli("run", "--scenario", scenario, "--json")
    assert result.returncode == 0, result.stderr
    snapshot = json.loads(result.stdout)
    assert snapshot["formation"] == "line"
    assert len(snapshot["agents"]) == 5
    assert invariants.violations(snapshot) == []


def test_run_png_writes_a_png(tmp_path):
    out = tmp_path / "formation.png"
    result = run_cli("run", "--agents", "4", "--png", out)
    assert result.returncode == 0, result.stderr
    assert "invariants  all hold" in result.stdout
    assert out.read_bytes().startswith(PNG_MAGIC)


def test_demo_writes_picture_and_snapshot(tmp_path):
    out = tmp_path / "demo"
    result = run_cli("demo", "--out", out)
    assert result.returncode == 0, result.stderr
    assert "invariants  all hold" in result.stdout
    assert (out / "demo.png").read_bytes().startswith(PNG_MAGIC)
    snapshot = json.loads((out / "snapshot.json").read_text(encoding="utf-8"))
    assert snapshot["formation"] == "wedge"
    assert invariants.violations(snapshot) == []


# --- bad input ---------------------------------------------------------------------------

MALFORMED_JSON = '{"events": [\n  {"t": 0,, }\n]}'

BAD_RUNS = [
    pytest.param(["--formation", "blob"], "blob", id="unknown-formation"),
    pytest.param(["--agents", "abc"], "abc", id="agents-not-a-number"),
    pytest.param(["--agents", "-2"], "-2", id="agents-negative"),
    pytest.param(["--latency", "0"], "latency", id="latency-zero"),
    pytest.param(["--switch", "line@x"], "line@x", id="switch-time-not-a-number"),
    pytest.param(["--scenario", "{bad}"], "bad.json", id="scenario-malformed-json"),
    pytest.param(["--scenario", "{good}", "--agents", "3"], "--agents", id="scenario-and-agents"),
    pytest.param(["--agents", "1000000000"], "at most 1,000,000", id="agents-beyond-the-bound"),
    pytest.param(["--scenario", "{deep}"], "nested deeper", id="scenario-nested-100000-deep"),
]


@pytest.mark.parametrize(("args", "named"), BAD_RUNS)
def test_bad_run_input_exits_2_with_one_line_and_no_output(tmp_path, args, named):
    (tmp_path / "bad.json").write_text(MALFORMED_JSON, encoding="utf-8")
    (tmp_path / "good.json").write_text(json.dumps(EXAMPLE_SCENARIO), encoding="utf-8")
    deep = '{"formation": "wedge", "events": ' + "[" * 100_000 + "]" * 100_000 + "}"
    (tmp_path / "deep.json").write_text(deep, encoding="utf-8")
    inputs = files_under(tmp_path)
    out = tmp_path / "out.png"
    names = {k: tmp_path / f"{k}.json" for k in ("bad", "good", "deep")}
    args = [a.format(**names) for a in args]
    result = run_cli("run", *args, "--png", out)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].strip(), result.stderr
    assert named in lines[0]
    assert result.stdout == ""
    assert files_under(tmp_path) == inputs, "no output file on bad input"


def test_png_into_missing_folder_exits_2_before_running(tmp_path):
    out = tmp_path / "no-such-folder" / "out.png"
    result = run_cli("run", "--agents", "4", "--png", out)
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and "no-such-folder" in lines[0], result.stderr
    assert result.stdout == ""
    assert files_under(tmp_path) == set()
    assert not out.parent.exists()


def test_demo_into_folder_under_a_file_exits_2_with_one_line(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder", encoding="utf-8")
    result = run_cli("demo", "--out", blocker / "demo")
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and "a-file" in lines[0], result.stderr
    assert files_under(tmp_path) == {blocker}


def test_engine_flag_gives_the_same_snapshot_with_either_engine():
    common = ("run", "--agents", "40", "--sequential", "--arrival", "random", "--json")
    snaps = [json.loads(run_cli(*common, "--engine", e).stdout) for e in ("messages", "waves")]
    assert snaps[0] == snaps[1] and snaps[0]["metrics"]["joins"] == 39


def test_spatial_flags_reach_the_model():
    result = run_cli(
        "run", "--mode", "spatial", "--agents", "6", "--formation-velocity", "0.1", "--json"
    )
    snap = json.loads(result.stdout)
    assert snap["mode"] == "spatial" and invariants.violations(snap) == []
    bad = run_cli("run", "--engine", "waves", "--loss", "0.1")
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "engine 'waves'" in bad.stderr


def test_an_unknown_scenario_key_lists_each_allowed_key_once(tmp_path):
    scenario = tmp_path / "bad.json"
    scenario.write_text(json.dumps({**EXAMPLE_SCENARIO, "beacon_perod": 2.0}), encoding="utf-8")
    result = run_cli("run", "--scenario", scenario)
    assert result.returncode == 2 and "'beacon_perod'" in result.stderr, result.stderr
    allowed = result.stderr.strip().split("allowed: ")[1].split(", ")
    assert len(allowed) == len(set(allowed)), f"a key named twice: {allowed}"
    assert {"beacon_period", "events", "obstacles"} <= set(allowed)


def test_the_demo_prints_the_times_its_figure_shows(tmp_path, monkeypatch, capsys):
    from matplotlib.figure import Figure
    from matplotlib.text import Text

    from model.io.cli import main

    drawn: list[str] = []
    save = Figure.savefig

    def read_then_save(fig, *args, **kwargs):
        drawn.extend(t.get_text() for t in fig.findobj(Text))
        return save(fig, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", read_then_save)
    assert main(["demo", "--out", str(tmp_path / "demo")]) == 0
    printed = re.findall(r"at rest at t=(\S+)", capsys.readouterr().out)
    shown = [m for text in drawn for m in re.findall(r"\bt = ([\d.]+)\)", text)]
    assert len(printed) == 3 and printed[0] == "212", printed
    assert shown == printed, f"console {printed}, figure {shown}"

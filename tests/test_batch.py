"""The sweep runner: grids as data, stable run keys, resumable Parquet results, any backend."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from batch import ResultStore, load_sweep, parse_sweep, read_table, run_key, run_sweep
from batch.sweep import SHIPPED

ROOT = Path(__file__).resolve().parents[1]
VOLATILE = ["wall_time"]

SMALL = """
description = "test"
seeds = [0, 1]
[parameters]
n_agents = [3, 5]
formation = ["wedge", "column"]
arrival = "leader"
sequential = true
arrival_interval = 1.0
"""

# Long enough (a few seconds) to be killed half way.
SLOW = """
description = "slow enough to kill"
seeds = 12
[parameters]
n_agents = [60, 90]
formation = ["wedge", "line"]
arrival = "random"
sequential = true
arrival_interval = 1.0
"""


def batch(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "batch", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=600,
        **kw,
    )


def table(folder: Path, name: str) -> pd.DataFrame:
    """A table sorted so that two runs of the same sweep compare equal."""
    frame = read_table(folder, name).drop(columns=VOLATILE, errors="ignore")
    keys = ["run_key", "join"] if name == "joins" else ["run_key"]
    return frame.sort_values(keys).reset_index(drop=True)


def test_lists_expand_scalars_stay_and_seeds_replicate():
    sweep = parse_sweep(SMALL)
    runs = list(sweep.runs())
    assert len(sweep) == len(runs) == 2 * 2 * 2
    assert {r.kwargs["n_agents"] for r in runs} == {3, 5}
    assert {r.kwargs["arrival"] for r in runs} == {"leader"}
    assert sorted({r.seed for r in runs}) == [0, 1]
    assert len({r.key for r in runs}) == len(runs), "every run has its own key"


def test_switch_scripts_are_a_list_of_scripts():
    sweep = parse_sweep(
        'seeds = 1\n[parameters]\nformation = "wedge"\n'
        'switches = [[], ["line@200", "column@400"], "column@50"]\n'
    )
    scripts = [r.kwargs["switches"] for r in sweep.runs()]
    assert scripts == [[], ["line@200", "column@400"], ["column@50"]]


def test_run_keys_are_stable_across_processes():
    specs = list(parse_sweep(SMALL).runs())
    code = (
        "from batch import parse_sweep; import sys; "
        "print(' '.join(r.key for r in parse_sweep(sys.stdin.read()).runs()))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], input=SMALL, capture_output=True, text=True, cwd=ROOT
    )
    assert out.stdout.split() == [r.key for r in specs]
    assert run_key({"a": 1, "b": [1, 2]}, 3) == run_key({"b": (1, 2), "a": 1}, 3)


@pytest.mark.parametrize(
    ("text", "named"),
    [
        ("seeds = 2\nbogus = 1\n", "'bogus'"),
        ("[parameters]\nn_agent = [3]\n", "'n_agent'"),
        ("[parameters]\nn_agents = []\n", "empty"),
        ("[parameters]\nn_agents = [3, 0]\n", "n_agents 0"),
        ("[parameters]\nn_agents = ['ten']\n", "'ten'"),
        ("[parameters]\narrival = 'nearest'\n", "'nearest'"),
        ("[parameters]\nformation = 'blob'\n", "'blob'"),
        ("seeds = 0\n", "seeds 0"),
        ("seeds = [1, 1]\n", "twice"),
        ("time_limit = -1\n", "time_limit"),
        ("[parameters\n", "TOML"),
        ('[parameters]\nformation = "line"\nswitches = [["line@5"]]\n', "already 'line'"),
    ],
)
def test_bad_sweep_files_are_rejected_with_one_line_and_nothing_written(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "results"
    proc = batch("run", str(path), "--out", str(out), "--no-progress")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists(), "nothing written for a bad sweep"


def test_every_shipped_sweep_is_valid():
    names = {p.stem for p in SHIPPED.glob("*.toml")}
    assert {"default", "smoke", "complexity"} <= names
    for path in SHIPPED.glob("*.toml"):
        assert len(load_sweep(path)) > 0


def test_smoke_sweep_end_to_end_from_the_command_line(tmp_path):
    out = tmp_path / "smoke"
    proc = batch("run", "smoke", "--out", str(out), "--workers", "2", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    sweep = load_sweep(SHIPPED / "smoke.toml")
    runs, joins = read_table(out, "runs"), read_table(out, "joins")
    assert len(runs) == len(sweep) and runs["run_key"].is_unique
    assert (runs["violations"] == "").all() and runs["at_rest"].all()
    assert len(joins) == int((runs["n_agents"] - 1).sum())
    assert set(joins["run_key"]) == set(runs["run_key"])
    assert (out / "sweep.toml").read_text() == (SHIPPED / "smoke.toml").read_text()
    status = batch("status", str(out))
    assert f"{len(sweep)} done, 0 failed, 0 left" in status.stdout
    listing = batch("list")
    assert "smoke" in listing.stdout and "default" in listing.stdout


def test_a_rerun_into_the_same_folder_skips_what_is_there(tmp_path):
    sweep = parse_sweep(SMALL)
    first = run_sweep(sweep, tmp_path / "r", progress=False)
    again = run_sweep(sweep, tmp_path / "r", progress=False)
    assert (first.done, again.done, again.skipped) == (len(sweep), 0, len(sweep))
    assert len(read_table(tmp_path / "r", "runs")) == len(sweep)


def test_a_folder_with_another_sweep_is_refused(tmp_path):
    run_sweep(parse_sweep(SMALL), tmp_path / "r", progress=False)
    other = tmp_path / "other.toml"
    other.write_text(SMALL.replace("[0, 1]", "[5]"))
    proc = batch("run", str(other), "--out", str(tmp_path / "r"), "--no-progress")
    assert proc.returncode == 2 and "different sweep" in proc.stderr


def start_slow_sweep(tmp_path: Path, out: Path, workers: str, **popen) -> subprocess.Popen:
    """Start the slow sweep in a subprocess and return once its first chunk is committed."""
    path = tmp_path / "slow.toml"
    path.write_text(SLOW)
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "batch",
            "run",
            str(path),
            "--out",
            str(out),
            "--workers",
            workers,
            "--no-progress",
        ],
        cwd=ROOT,
        **popen,
    )
    deadline = time.monotonic() + 300
    while not list((out / "chunks").glob("part-*.json")) and time.monotonic() < deadline:
        time.sleep(0.1)
    return proc


def test_resume_after_kill_9_gives_the_uninterrupted_result(tmp_path):
    killed = tmp_path / "killed"
    proc = start_slow_sweep(
        tmp_path,
        killed,
        "2",
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    path = tmp_path / "slow.toml"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    done_before, _ = ResultStore(killed).written_keys()
    total = len(parse_sweep(SLOW))
    assert 0 < len(done_before) < total, "the kill must land half way"
    resumed = batch("run", str(path), "--out", str(killed), "--resume", "--no-progress")
    assert resumed.returncode == 0, resumed.stderr
    whole = tmp_path / "whole"
    run_sweep(parse_sweep(SLOW), whole, workers=2, progress=False)
    pd.testing.assert_frame_equal(table(killed, "runs"), table(whole, "runs"))
    pd.testing.assert_frame_equal(table(killed, "joins"), table(whole, "joins"))


def test_local_processes_and_a_dask_local_cluster_give_identical_results(tmp_path):
    sweep = parse_sweep(SMALL)
    run_sweep(sweep, tmp_path / "one", workers=1, progress=False)
    run_sweep(sweep, tmp_path / "pool", workers=2, progress=False)
    run_sweep(sweep, tmp_path / "dask", dask_local=2, progress=False)
    for name in ("runs", "joins"):
        ref = table(tmp_path / "one", name)
        pd.testing.assert_frame_equal(ref, table(tmp_path / "pool", name))
        pd.testing.assert_frame_equal(ref, table(tmp_path / "dask", name))


def test_a_run_that_fails_is_recorded_and_the_sweep_goes_on(tmp_path):
    path = tmp_path / "limit.toml"
    path.write_text("time_limit = 0.000001\n" + SMALL)
    proc = batch("run", str(path), "--out", str(tmp_path / "r"), "--workers", "1", "--no-progress")
    assert proc.returncode == 1
    errors = read_table(tmp_path / "r", "errors")
    runs = read_table(tmp_path / "r", "runs")
    assert len(errors) + len(runs) == len(parse_sweep(SMALL))
    assert len(errors) >= 1
    assert errors["error"].str.contains("time limit").all()
    assert json.loads(errors["params"].iloc[0])["arrival"] == "leader"
    assert "Traceback" in errors["traceback"].iloc[0]


def test_ctrl_c_stops_cleanly_and_keeps_what_finished(tmp_path):
    out = tmp_path / "r"
    proc = start_slow_sweep(
        tmp_path, out, "1", stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stdout and "Traceback" not in stderr
    done, _ = ResultStore(out).written_keys()
    assert len(read_table(out, "runs")) == len(done) > 0


def test_keywords_added_later_leave_the_run_keys_of_stored_results_unchanged():
    # keys computed by the code that stored the first results (commit 6caa802)
    for name, first, last in (
        ("smoke", "00fe585d797da65e", "f5bc457a03bf26db"),
        ("default", "ed6992679baf7857", "e5bccbf501b250a0"),
    ):
        runs = list(load_sweep(f"batch/sweeps/{name}.toml").runs())
        assert (runs[0].key, runs[-1].key) == (first, last), name

"""The sweep runner: grids as data, stable run keys, resumable Parquet results, any backend."""

from __future__ import annotations

import dataclasses
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from batch import ResultStore, load_sweep, parse_sweep, read_table, run_key, run_sweep
from batch.cost import expected_cost
from batch.execute import run_one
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
seeds = 36  # (about 6 s of runs here: a signal after the first chunk finds most still to do)
[parameters]
n_agents = [60, 90]
formation = ["wedge", "line"]
arrival = "random"
sequential = true
arrival_interval = 1.0
"""


def batch_cli(*args: str, **kw) -> subprocess.CompletedProcess:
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
        ("[parameters]\narrival = ['random']\n[seeds_by.arival]\nrandom = 1\n", "'arival'"),
        ("[parameters]\narrival = ['random']\n[seeds_by.arrival]\nleader = 1\n", "'leader'"),
        ("[parameters]\narrival = ['leader']\n[seeds_by.arrival]\nleader = 0\n", "seeds 0"),
        ("seeds_by = 3\n", "seeds_by 3"),
        ("[parameters]\nlatency = [1, 1.0]\n", "1 and 1.0 are the same value"),
        ("[parameters]\nlatency = " + "[" * 5000 + "]" * 5000 + "\n", "nested deeper"),
        ("[parameters]\nn_agents = [3, 10000000]\n", "at most 1,000,000"),
        (
            "[parameters]\narrival = 'leader'\nformation = 'line'\n"
            "[seeds_by.arrival]\nleader = 1\n[seeds_by.formation]\nline = 2\n",
            "seeds_by.arrival.leader and seeds_by.formation.line",
        ),
    ],
)
def test_bad_sweep_files_are_rejected_with_one_line_and_nothing_written(tmp_path, text, named):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "results"
    proc = batch_cli("run", str(path), "--out", str(out), "--no-progress")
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
    proc = batch_cli("run", "smoke", "--out", str(out), "--workers", "2", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    sweep = load_sweep(SHIPPED / "smoke.toml")
    runs, joins = read_table(out, "runs"), read_table(out, "joins")
    assert len(runs) == len(sweep) and runs["run_key"].is_unique
    assert (runs["violations"] == "").all() and runs["at_rest"].all()
    assert len(joins) == int((runs["n_agents"] - 1).sum())
    assert set(joins["run_key"]) == set(runs["run_key"])
    assert (out / "sweep.toml").read_text() == (SHIPPED / "smoke.toml").read_text()
    assert set(runs["switches"]) == {"", "column@40"}, "the switch script as the sweep gives it"
    assert (runs["switches_done"] == (runs["switches"] != "")).all()
    status = batch_cli("status", str(out))
    assert f"{len(sweep)} done, 0 failed, 0 left" in status.stdout
    listing = batch_cli("list")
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
    proc = batch_cli("run", str(other), "--out", str(tmp_path / "r"), "--no-progress")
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
        # A shell that runs the tests as a background job ignores SIGINT, and a child that
        # starts with it ignored never raises KeyboardInterrupt: give the sweep the default.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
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
    resumed = batch_cli("run", str(path), "--out", str(killed), "--resume", "--no-progress")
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
    proc = batch_cli(
        "run", str(path), "--out", str(tmp_path / "r"), "--workers", "1", "--no-progress"
    )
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
    # keys computed by the code that stored the first results (commit 6caa802), of runs
    # the shipped sweeps still hold
    smoke = {"00fe585d797da65e", "43a33792736c2521", "82a45578de5e0c09", "7188af001612b4d1"}
    default = {"ed6992679baf7857", "c8b9ea3966179429", "d32efc3bad83dcbe", "9e5382c5435eea47"}
    for name, keys in (("smoke", smoke), ("default", default)):
        runs = {run.key for run in load_sweep(f"batch/sweeps/{name}.toml").runs()}
        assert keys <= runs, name


# --- issue 12, section 4: sweeps and commands as a user runs them -------------------------

SEEDS_BY = """
description = "random arrivals with three seeds, the leader once"
seeds = 3
[parameters]
n_agents = [4, 6]
formation = "wedge"
arrival = ["random", "leader"]
sequential = true
arrival_interval = 1.0
[seeds_by.arrival]
leader = [7]
"""


def test_seeds_by_gives_the_named_values_their_own_seeds():
    sweep = parse_sweep(SEEDS_BY)
    runs = [(r.kwargs["arrival"], r.kwargs["n_agents"], r.seed) for r in sweep.runs()]
    assert len(sweep) == len(runs) == 2 * 3 + 2 * 1
    assert sorted(s for a, _, s in runs if a == "leader") == [7, 7]
    assert sorted(s for a, n, s in runs if a == "random" and n == 4) == [0, 1, 2]


def test_seeds_by_a_size_gives_that_size_its_own_seeds():
    text = SEEDS_BY.replace('arrival = ["random", "leader"]', 'arrival = "random"')
    text = text.replace("[seeds_by.arrival]\nleader = [7]", '[seeds_by.n_agents]\n"6" = 1')
    runs = [(r.kwargs["n_agents"], r.seed) for r in parse_sweep(text).runs()]
    assert sorted(runs) == [(4, 0), (4, 1), (4, 2), (6, 0)]
    with pytest.raises(
        ValueError, match="'5' is not a value of n_agents in this sweep; allowed: 4, 6"
    ):
        parse_sweep(text.replace('"6" = 1', '"5" = 1'))


def test_costliest_runs_come_first_and_the_order_changes_no_result(tmp_path):
    sweep = parse_sweep(SEEDS_BY.replace("[4, 6]", "[3, 9, 5]"))
    sizes = [r.kwargs["n_agents"] for r in sweep.runs()]
    assert sizes == sorted(sizes, reverse=True) and sizes[0] == 9
    run_sweep(sweep, tmp_path / "r", progress=False)
    backwards = ResultStore(tmp_path / "backwards")  # the runs one by one, cheapest first
    backwards.prepare(sweep)
    for spec in reversed(list(sweep.runs())):
        backwards.write_chunk([run_one(spec)])
    for name in ("runs", "joins"):
        pd.testing.assert_frame_equal(table(tmp_path / "r", name), table(backwards.root, name))


def test_the_progress_bar_moves_by_expected_cost_not_by_run_count(tmp_path):
    path = tmp_path / "uneven.toml"
    # one run of 250 agents (about half a second) and three small ones
    path.write_text(SMALL.replace("[3, 5]", "[250, 100, 30, 10]").replace("[0, 1]", "1"))
    path.write_text(path.read_text().replace('["wedge", "column"]', '"wedge"'))
    proc = batch_cli("run", str(path), "--out", str(tmp_path / "r"), "--workers", "1")
    assert proc.returncode == 0, proc.stderr
    shown = [
        (int(pct), int(done), int(of))
        for pct, done, of in re.findall(r"(\d+)%\|[^|]*\| (\d+)/(\d+) runs", proc.stderr)
    ]
    costs = [expected_cost({"n_agents": n}) for n in (250, 100, 30, 10)]
    shares = [round(100 * sum(costs[:k]) / sum(costs)) for k in range(5)]
    assert shares[1] == 85, "the big run is 85% of the work: a count would say 25%"
    assert shown[0] == (0, 0, 4) and shown[-1] == (100, 4, 4), proc.stderr
    assert (85, 1, 4) in shown, proc.stderr  # printed once the big run is in
    assert all(pct == shares[done] and of == 4 for pct, done, of in shown), proc.stderr


def closed_port() -> int:
    """A loopback port nothing listens on."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def assert_one_line_exit_2_nothing_written(proc, out: Path, named: str) -> None:
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and named in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    assert proc.stdout == "" and not out.exists(), "nothing written"


def test_a_scheduler_nobody_listens_at_is_one_line_exit_2_and_nothing_written(tmp_path):
    out = tmp_path / "r"
    address = f"tcp://127.0.0.1:{closed_port()}"
    proc = batch_cli("run", "smoke", "--out", str(out), "--scheduler", address)
    assert_one_line_exit_2_nothing_written(proc, out, address)
    assert "Connection refused" in proc.stderr, "refused at once, not after a timeout"


def test_a_scheduler_address_that_is_no_address_is_one_line_exit_2(tmp_path):
    out = tmp_path / "r"
    proc = batch_cli("run", "smoke", "--out", str(out), "--scheduler", "localhost")
    assert_one_line_exit_2_nothing_written(proc, out, "'localhost'")
    assert "tcp://host:8786" in proc.stderr


def test_a_port_that_answers_but_is_no_dask_scheduler_is_one_line_exit_2(tmp_path):
    server = socket.create_server(("127.0.0.1", 0))
    answer = b"HTTP/1.0 200 OK\r\n\r\nhello\n" * 4

    def serve() -> None:
        with server:
            while True:
                try:
                    conn, _ = server.accept()
                except OSError:
                    return
                with conn:
                    conn.sendall(answer)

    threading.Thread(target=serve, daemon=True).start()
    out = tmp_path / "r"
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    proc = batch_cli("run", "smoke", "--out", str(out), "--scheduler", address)
    server.close()
    assert_one_line_exit_2_nothing_written(proc, out, "not a Dask scheduler")


def test_an_existing_scheduler_runs_the_sweep_with_the_same_results(tmp_path):
    from distributed import LocalCluster

    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    run_sweep(parse_sweep(SMALL), tmp_path / "local", progress=False)
    with LocalCluster(
        n_workers=1, processes=False, protocol="tcp", dashboard_address=None
    ) as cluster:
        proc = batch_cli(
            "run", str(path), "--out", str(tmp_path / "dask"), "--scheduler",
            cluster.scheduler_address, "--no-progress",
        )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    for name in ("runs", "joins"):
        local, dask = table(tmp_path / "local", name), table(tmp_path / "dask", name)
        pd.testing.assert_frame_equal(local, dask)


def test_a_misspelt_sweep_name_lists_the_shipped_sweeps(tmp_path):
    out = tmp_path / "r"
    proc = batch_cli("run", "smok", "--out", str(out))
    assert_one_line_exit_2_nothing_written(proc, out, "'smok'")
    line = proc.stderr.strip()
    assert "did you mean 'smoke'?" in line
    assert line.endswith("shipped: " + ", ".join(sorted(p.stem for p in SHIPPED.glob("*.toml"))))


def test_an_unknown_parameter_lists_each_allowed_key_once(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[parameters]\nn_agent = 3\n")
    proc = batch_cli("run", str(path), "--out", str(tmp_path / "r"))
    allowed = proc.stderr.strip().split("allowed: ")[1].split(", ")
    assert len(allowed) == len(set(allowed)) and {"n_agents", "beacon_period"} <= set(allowed)


def test_the_runs_table_keeps_the_switch_script_and_counts_the_switches_apart(tmp_path):
    path = tmp_path / "switch.toml"
    path.write_text(
        'seeds = 1\n[parameters]\nn_agents = 5\nformation = "column"\narrival = "leader"\n'
        'switches = [[], ["line@30", "wedge@60"]]\nfailures = 1\n'
    )
    proc = batch_cli("run", str(path), "--out", str(tmp_path / "r"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    runs = read_table(tmp_path / "r", "runs").set_index("switches")
    assert sorted(runs.index) == ["", "line@30,wedge@60"]
    assert runs.loc["line@30,wedge@60", "switches_done"] == 2
    assert runs.loc["", "switches_done"] == 0
    assert (runs["failures"] == 1).all() and (runs["failures_done"] == 1).all()


def test_the_policies_a_shipped_sweep_runs_once_give_the_same_run_with_every_seed():
    for path in sorted(SHIPPED.glob("*.toml")):
        sweep = load_sweep(path)
        # (seeds_by on a size gives long runs fewer seeds: a cost, not a policy without chance)
        policies = {k: v for k, v in sweep.seeds_by.items() if k != "n_agents"}
        if not policies:
            continue
        small = [n for n in sweep.grid["n_agents"] if n <= 16] or [8]
        wide = dataclasses.replace(
            sweep, seeds=(0, 1, 2), seeds_by={}, grid={**sweep.grid, "n_agents": small}
        )
        once = [
            spec
            for spec in wide.runs()
            if any(dict(spec.params)[k] in values for k, values in policies.items())
        ]
        assert once, path.name
        rows = pd.DataFrame([run_one(spec)["run"] for spec in once])
        rows = rows.drop(columns=["run_key", "seed", "wall_time"]).astype(str)
        assert len(rows.drop_duplicates()) * 3 == len(rows), path.name


def test_results_folders_are_left_out_by_git(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("no git")
    repo = tmp_path / "repo"
    repo.mkdir()
    subprocess.run(["git", "init", "-q", str(repo)], check=True)
    proc = batch_cli("run", "smoke", "--out", str(repo / "my-results"), "--no-progress")
    assert proc.returncode == 0, proc.stderr
    status = subprocess.run(
        ["git", "status", "--porcelain", "--untracked-files=all"],
        cwd=repo, capture_output=True, text=True, check=True,
    )  # fmt: skip
    assert status.stdout == "", "a results folder anywhere is ignored"
    if (ROOT / ".git").exists():
        ignored = subprocess.run(["git", "check-ignore", "-q", "out2/"], cwd=ROOT)
        assert ignored.returncode == 0, "out2/ in the checkout is ignored"

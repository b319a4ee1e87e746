"""Writes the notebooks (without outputs) from the cells below; then run `ruff format notebooks`.

Each notebook's metadata says how many figures it draws (`formation.figures`): the notebook test
counts the images of the executed notebook against it.
"""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = '''import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from analysis import load
from analysis.locate import locate
from batch import parse_sweep, run_sweep

# A results folder written by `python -m batch run ...`, as FORMATION_RESULTS names it (from the
# directory Jupyter was started in, then the repository root); unset, a small sweep runs here.
SMALL_SWEEP = """
seeds = 3
[parameters]
n_agents = [4, 8, 16, 32, 64]
formation = ["wedge", "line", "column"]
arrival = ["random", "leader", "left_end", "right_end", "alternate_ends"]
sequential = true
arrival_interval = 1.0
"""
typed = os.environ.get("FORMATION_RESULTS")
if typed:
    found = locate(typed)
    print(found)
    RESULTS = found.path
else:
    RESULTS = Path(tempfile.mkdtemp()) / "small"
    print(f"FORMATION_RESULTS is not set: a small sweep into {RESULTS}")
    run_sweep(parse_sweep(SMALL_SWEEP), RESULTS, workers=2, progress=False)
results = load(RESULTS)
print(len(results.runs), "runs;", len(results.joins), "joins")'''

COMPLEXITY = [
    new_markdown_cell(
        "# Message complexity and the linear-complexity claim\n\n"
        "The thesis says its algorithm's computational complexity is linear in the number of "
        "agents. This notebook loads a sweep's results, plots how the costs grow with n, fits "
        "the growth exponents, and prints the verdict, with the same functions and the same "
        "rule as the report (`python -m analysis report`). Start it with "
        "`FORMATION_RESULTS=out/default ./scripts/notebooks` to use the default sweep; without "
        "`FORMATION_RESULTS` it runs a small sweep (n = 4 to 64) itself."
    ),
    new_code_cell(SETUP),
    new_markdown_cell(
        "## Total messages against n\n\n"
        "Log-log axes, one panel per formation, with guide lines ∝ n and ∝ n². What to see: "
        "every policy's line is far steeper than the ∝ n guide and runs nearly parallel to the "
        "∝ n² one, closer the larger n: assembling n agents one at a time costs about n²/2 "
        "messages in all."
    ),
    new_code_cell(
        "from analysis.growth import TITLES\n"
        "from analysis.plots import draw_growth\n\n"
        "runs = results.runs\n"
        "columns = len(results.formations)\n"
        "fig, axes = plt.subplots(1, columns, figsize=(4.7 * columns, 4), sharey=True, "
        "squeeze=False)\n"
        "axes = axes[0]\n"
        "for ax, formation in zip(axes, results.formations, strict=True):\n"
        "    draw_growth(ax, runs[runs['formation'] == formation], 'messages_total', "
        "results.policies)\n"
        "    ax.set_title(formation)\n"
        "axes[0].set_ylabel('messages')\n"
        "axes[0].legend(fontsize=8);"
    ),
    new_markdown_cell(
        "## Each agent's share: messages per agent and the busiest agent's load\n\n"
        "The same axes, all formations together. What to see: both follow the slope of the "
        "∝ n guide (a little flatter at small n), far from the ∝ n² one: the work of each "
        "agent, and of the busiest one, grows at most linearly with n."
    ),
    new_code_cell(
        "fig, axes = plt.subplots(1, 2, figsize=(11, 4))\n"
        "for ax, column, unit in zip(\n"
        "    axes,\n"
        "    ['messages_per_agent', 'max_messages_per_agent'],\n"
        "    ['messages per agent', 'messages the busiest agent received'],\n"
        "    strict=True,\n"
        "):\n"
        "    draw_growth(ax, runs, column, results.policies)\n"
        "    ax.set(title=TITLES[column], ylabel=unit)\n"
        "axes[0].legend(fontsize=8);"
    ),
    new_markdown_cell(
        "## Growth exponents and the verdict\n\n"
        "The rule that names a growth, the exponents per quantity (lowest and highest over the "
        "formations and arrival policies, and over each window of n), and the verdict: the "
        "same text as the report's for the same results folder."
    ),
    new_code_cell(
        "from analysis.rule import RULE\n"
        "from analysis.tables import compute\n"
        "from analysis.verdict import verdict\n\n"
        "tables = compute(results)\n"
        "print(RULE)\n"
        "display(tables.summary.round(3))\n"
        "print('\\n\\n'.join(verdict(tables).lines()))"
    ),
    new_markdown_cell(
        "## The exponent against the fitted window\n\n"
        "Each quantity's exponent fitted over n ≥ w for the last windows (band: lowest to "
        "highest over formations and policies). What to see: as the fit moves to larger n the "
        "exponents climb towards 2 (total messages, time to rest) and 1 (per agent, busiest "
        "agent): the lower-order terms of the costs fade."
    ),
    new_code_cell(
        "from analysis.plots import draw_windows\n\n"
        "fig, ax = plt.subplots(figsize=(7, 4))\n"
        "draw_windows(ax, tables.fits, ['messages_total', 'messages_per_agent', "
        "'max_messages_per_agent', 'time_to_rest'])\n"
        "ax.legend(fontsize=8);"
    ),
    new_markdown_cell(
        "## One join costs one message per member\n\n"
        "Messages caused by each join against the size m of the formation it joins (linear "
        "axes). What to see: the points lie on a line of slope 1: a join's waves visit every "
        "member once, so a join costs m plus a constant, and n joins about n²/2."
    ),
    new_code_cell(
        "from analysis.plots import draw_per_join\n\n"
        "display(tables.per_join.round(3))\n"
        "fit = tables.per_join[tables.per_join['formation'] == 'all'].iloc[0]\n"
        "fig, ax = plt.subplots(figsize=(7, 4))\n"
        "draw_per_join(ax, results.joins, fit, results.policies)\n"
        "ax.set_ylabel('messages caused by the join')\n"
        "ax.legend(fontsize=8);"
    ),
]

BALANCE = [
    new_markdown_cell(
        "# How the arrival order drives balances and leader reassignments\n\n"
        "Agents join wherever they meet the formation, so one-sided arrivals unbalance it and "
        "the leader must hand its role on again and again. This notebook compares the arrival "
        "policies, checks the closed forms the arrival order pins down against every run, and "
        "shows the formation before and after a balance maneuver. Start it with "
        "`FORMATION_RESULTS=out/default ./scripts/notebooks` to use the default sweep; without "
        "`FORMATION_RESULTS` it runs a small sweep itself."
    ),
    new_code_cell(SETUP),
    new_markdown_cell(
        "## Balance maneuvers and leader reassignments against n\n\n"
        "Linear axes, wedge runs (a line gives the same counts, a column none); markers are "
        "run means, lines the closed forms. What to see: the one-sided policies (leader, "
        "left end, right end) lie exactly on ⌊(n - 1)/2⌋, alternate ends stays at one "
        "maneuver, random arrivals grow linearly below them; leader reassignments repeat the "
        "balance counts, one hand-over per maneuver."
    ),
    new_code_cell(
        "from analysis.growth import TITLES\n"
        "from analysis.plots import draw_counts\n\n"
        "wedge = results.runs[results.runs['formation'] == 'wedge']\n"
        "fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)\n"
        "for ax, column in zip(axes, ['balance_maneuvers', 'leader_reassignments'], "
        "strict=True):\n"
        "    draw_counts(ax, wedge, column, results.policies)\n"
        "    ax.set_title(TITLES[column])\n"
        "axes[0].set_ylabel('count per run')\n"
        "axes[0].legend(fontsize=8);"
    ),
    new_markdown_cell(
        "The counts per policy (fitted where no closed form exists, with the interval's kind "
        "named), and each closed form checked against every run of the results folder."
    ),
    new_code_cell(
        "from analysis.tables import compute\n\n"
        "tables = compute(results)\n"
        "display(tables.balance.round(3))\n"
        "display(tables.closed_forms)"
    ),
    new_markdown_cell(
        "## A balance maneuver, step by step\n\n"
        "Four agents meet the leader of a wedge, one every 30 time units. A newcomer that meets "
        "the leader takes the slot on its right, so every second join makes the right side two "
        "longer. What to see: after the second join (t = 55) the leader has handed its role "
        "to its right neighbour, which moved forward two places, and the old leader is now a "
        "left follower; after the fourth the same happens again."
    ),
    new_code_cell(
        "from model import FormationModel\n"
        "from model.io.draw import draw_formation, legend_handles\n\n"
        "events = [{'t': 30.0 * k, 'arrive': 'leader'} for k in range(4)]\n"
        "model = FormationModel(events=events, formation='wedge', rng=0)\n"
        "snapshots = []\n"
        "for t in (25, 55, 85, 200):\n"
        "    model.run_until(t)\n"
        "    snapshots.append(model.snapshot())\n"
        "fig, axes = plt.subplots(1, 4, figsize=(16, 4))\n"
        "for ax, snap in zip(axes, snapshots, strict=True):\n"
        "    m = snap['metrics']\n"
        "    draw_formation(ax, snap, f\"t = {snap['time']:g}: {m['joins']} joins, \"\n"
        "                   f\"{m['balance_maneuvers']} balances\")\n"
        "fig.legend(handles=legend_handles(), loc='lower center', ncol=6, frameon=False)\n"
        "fig.tight_layout(rect=(0, 0.08, 1, 1))"
    ),
]

#: How many figures each notebook draws (one image output per plotting cell).
FIGURES = {"complexity.ipynb": 4, "balance_and_leaders.ipynb": 2}


def write(name: str, cells: list) -> None:
    """Write one notebook with a Python 3 kernel, no outputs, and its figure count."""
    nb = new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nb.metadata["formation"] = {"figures": FIGURES[name]}
    nbformat.write(nb, HERE / name)


if __name__ == "__main__":
    write("complexity.ipynb", COMPLEXITY)
    write("balance_and_leaders.ipynb", BALANCE)

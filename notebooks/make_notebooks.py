"""Writes the notebooks (without outputs) from the cells below; then run `ruff format notebooks`."""

from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

HERE = Path(__file__).resolve().parent

SETUP = '''import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

from analysis import load
from batch import parse_sweep, run_sweep

# A results folder written by `python -m batch run ...`; unset, a small sweep is run here.
RESULTS = os.environ.get("FORMATION_RESULTS")
SMALL_SWEEP = """
seeds = 3
[parameters]
n_agents = [4, 8, 16, 32, 64]
formation = ["wedge", "line", "column"]
arrival = ["random", "leader", "left_end", "right_end", "alternate_ends"]
sequential = true
arrival_interval = 1.0
"""
if RESULTS is None:
    RESULTS = Path(tempfile.mkdtemp()) / "small"
    run_sweep(parse_sweep(SMALL_SWEEP), RESULTS, workers=2, progress=False)
results = load(RESULTS)
print(len(results.runs), "runs;", len(results.joins), "joins")'''

COMPLEXITY = [
    new_markdown_cell(
        "# Message complexity and the linear-complexity claim\n\n"
        "The thesis says the algorithm's computational complexity is linear in the number of "
        "agents. This notebook loads a sweep's results, plots how the costs grow with n, fits "
        "the growth exponents with bootstrap intervals over seeds, and prints the verdict the "
        "fits support. Set `FORMATION_RESULTS` to a results folder to use your own sweep."
    ),
    new_code_cell(SETUP),
    new_markdown_cell("## Total messages against n, one line per arrival policy"),
    new_code_cell(
        "from analysis.report import POLICY_COLOURS, POLICY_STYLE\n\n"
        "fig, ax = plt.subplots(figsize=(6, 4))\n"
        "for policy in results.policies:\n"
        "    part = results.runs[results.runs['arrival'] == policy]\n"
        "    means = part.groupby('n_agents')['messages_total'].mean()\n"
        "    marker, dash = POLICY_STYLE[policy]\n"
        "    ax.plot(means.index, means, marker=marker, ls=dash, mfc='none',\n"
        "            color=POLICY_COLOURS[policy], label=policy)\n"
        "ax.set(xscale='log', yscale='log', xlabel='number of agents n', ylabel='messages')\n"
        "ax.legend(title='arrival policy');"
    ),
    new_markdown_cell("## Growth exponents and the verdict"),
    new_code_cell(
        "from analysis.report import fit_growth, fit_per_join, verdict\n\n"
        "fits = fit_growth(results)\n"
        "per_join = fit_per_join(results)\n"
        "display(fits[fits['arrival'] == 'all'][['quantity', 'formation', 'exponent', 'low', "
        "'high', 'growth']].round(3))\n"
        "display(per_join.round(3))\n"
        "for sentence in verdict(fits, per_join):\n"
        "    print(sentence)"
    ),
    new_markdown_cell(
        "## One join costs one message per member\n\n"
        "Each join passes a wave over every member, so its cost is m plus a constant; summed "
        "over a formation assembled one agent at a time that is about n²/2."
    ),
    new_code_cell(
        "joins = results.joins\n"
        "fig, ax = plt.subplots(figsize=(6, 4))\n"
        "means = joins.groupby('size_before')['messages'].mean()\n"
        "ax.plot(means.index, means, '.', label='mean over runs')\n"
        "row = per_join[per_join['formation'] == 'all'].iloc[0]\n"
        "ax.plot(means.index, row['intercept'] + row['slope'] * means.index, label='fit')\n"
        "ax.set(xlabel='formation size m at the join', ylabel='messages of the join')\n"
        "ax.legend();"
    ),
]

BALANCE = [
    new_markdown_cell(
        "# How the arrival order drives balances and leader reassignments\n\n"
        "Agents join wherever they meet the formation, so one-sided arrivals unbalance it and "
        "the leader must hand its role on again and again. This notebook compares the arrival "
        "policies and shows the formation before and after a balance maneuver."
    ),
    new_code_cell(SETUP),
    new_markdown_cell("## Balance maneuvers and leader reassignments against n"),
    new_code_cell(
        "from analysis.report import POLICY_COLOURS, POLICY_STYLE\n\n"
        "runs = results.runs[results.runs['formation'] != 'column']\n"
        "fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)\n"
        "for ax, column in zip(axes, ['balance_maneuvers', 'leader_reassignments'], strict=True):\n"
        "    for policy in results.policies:\n"
        "        means = runs[runs['arrival'] == policy].groupby('n_agents')[column].mean()\n"
        "        marker, dash = POLICY_STYLE[policy]\n"
        "        ax.plot(means.index, means, marker=marker, ls=dash, mfc='none',\n"
        "                color=POLICY_COLOURS[policy], label=policy)\n"
        "    ax.set(xscale='log', xlabel='number of agents n', title=column.replace('_', ' '))\n"
        "axes[0].set_ylabel('count per run')\n"
        "axes[0].legend(title='arrival policy');"
    ),
    new_code_cell(
        "table = runs.groupby(['arrival', 'n_agents'])[['balance_maneuvers', 'joins_left', "
        "'joins_right']].mean().unstack(0)\n"
        "table.round(1)"
    ),
    new_markdown_cell(
        "## A balance maneuver, step by step\n\n"
        "Four agents meet the leader of a wedge one after the other: every second join makes "
        "the right side two longer, and the leader hands its role to its right neighbour while "
        "the right side moves forward two places."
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


def write(name: str, cells: list) -> None:
    """Write one notebook with a Python 3 kernel and no outputs."""
    nb = new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nbformat.write(nb, HERE / name)


if __name__ == "__main__":
    write("complexity.ipynb", COMPLEXITY)
    write("balance_and_leaders.ipynb", BALANCE)

# ---
# jupyter:
#   jupytext:
#     formats: ipynb,py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Results: success rates per model, task and stage
#
# Reads run directories (`run.json`, `config.yaml`, `eval/eval_results.json`) under `OUTPUTS` with the
# tested loader in `act_iace.evaluation`; this notebook only calls library functions. Set the
# environment variable `ACT_IACE_OUTPUTS` to point it elsewhere (the test suite does).

# %%
import os
from pathlib import Path

from IPython.display import Markdown, display

from act_iace.analysis.claims import check, to_brief
from act_iace.analysis.curves import curves_figure, load_curves
from act_iace.analysis.curves import to_markdown as curves_markdown
from act_iace.analysis.paper_table import build as paper_build
from act_iace.analysis.paper_table import seed_dots_figure
from act_iace.analysis.paper_table import to_markdown as paper_markdown
from act_iace.analysis.plots import success_bars
from act_iace.analysis.runs import find_runs
from act_iace.analysis.seed_spread import compare as seed_compare
from act_iace.analysis.seed_spread import to_markdown as seed_markdown
from act_iace.analysis.table import build_table, to_markdown, to_summary
from act_iace.evaluation.attention import attention_figure, attention_for_run, pick_attention_run

OUTPUTS = Path(os.environ.get("ACT_IACE_OUTPUTS", "outputs"))
runs = find_runs(OUTPUTS)
print(f"{len(runs)} run directories under {OUTPUTS}; {sum(r.complete for r in runs)} trained and evaluated")

# %% [markdown]
# ## Table I: mean over seeds [Wilson 95% interval from pooled episodes]

# %%
table = build_table(runs)
for problem in table.problems:
    print("warning:", problem)
display(Markdown(to_markdown(table)))

# %% [markdown]
# ## Both execution modes side by side (the README's view): each task's overall success
#
# The grid keeps each mode's results as `eval/eval_results_<mode>.json`; a mode no run has is left out.

# %%
MODES = ["chunk25", "ensemble"]
runs_of_mode = {mode: find_runs(OUTPUTS, mode=mode) for mode in MODES}  # read once, used below
by_mode = [(mode, build_table(runs_of_mode[mode], mode=mode)) for mode in MODES]
by_mode = [(mode, t) for mode, t in by_mode if t.cells]
if by_mode:
    display(Markdown(to_summary(by_mode)))
else:
    print(f"no run under {OUTPUTS} has eval/eval_results_<mode>.json for a mode of {MODES}")

# %% [markdown]
# ## The paper's layout, and a dot per training seed
#
# Asynchronous tasks then synchronous ones, each kind's mean beside its tasks, a table per mode (the
# README's full table; `python -m act_iace.analysis.paper_table <dir> --mode chunk25,ensemble`); then each
# model's mean as a bar and each training seed as a dot, so the spread the seed makes is seen at a glance.

# %%
paper = [paper_build(runs_of_mode[mode], mode) for mode, _ in by_mode]
paper = [t for t in paper if t.rates]
for t in paper:
    display(Markdown(paper_markdown(t)))
if paper:
    fig = seed_dots_figure(paper)

# %% [markdown]
# ## The paper's claims, tested over training runs
#
# Each claim (IACE-split first on asynchronous tasks, IACE-single first on synchronous ones, both ahead
# of ACT and of their ablations over the two kinds) as comparisons over training runs: one unit per
# (task, training seed), the sign-flip test over the units, Holm within each claim set
# (`act_iace.analysis.claims`; every comparison: `python -m act_iace.analysis.claims <dir> --mode
# chunk25,ensemble`). Runs without per-episode outcomes pair with nothing, so their claims wait.

# %%
claims = [c for mode, _ in by_mode for c in check(runs_of_mode[mode], mode)]
if claims:
    display(Markdown(to_brief(claims, [mode for mode, _ in by_mode])))
else:
    print("no synchronous or asynchronous task in both modes' results under", OUTPUTS)

# %% [markdown]
# ## One model, two training seeds
#
# How far the training seed alone moves a model, the reason the claims take the run as the unit: each
# model is paired with itself trained on another seed, on the same evaluation episodes
# (`act_iace.analysis.seed_spread`; `python -m act_iace.analysis.seed_spread <dir> --mode chunk25`): a
# decided row is a gap that the training seed alone made.

# %%
for mode, _ in by_mode:
    spread = seed_compare(runs_of_mode[mode], mode)
    if spread.rows:
        display(Markdown(seed_markdown(spread)))
    else:
        print(f"{mode}: no model has two training seeds on the same evaluation episodes under", OUTPUTS)

# %% [markdown]
# ## Success per task (last stage), error bars = Wilson 95% interval

# %%
if table.tasks:
    axes = success_bars(table)

# %% [markdown]
# ## Learning curves: validation L1 against the training step, a panel per task

# %%
curves, skipped = load_curves(runs, "val/l1")
if curves:
    fig = curves_figure(curves, "val/l1", log_y=True)
    display(Markdown(curves_markdown(curves, "val/l1")))
else:
    print("no run with val/l1 in its metrics.jsonl under", OUTPUTS)

# %% [markdown]
# ## IACE attention between the two arms' tokens
#
# Head-averaged self-attention of the last IACE layer for the first observation of an evaluation
# episode (seed 100000), and the attention mass each segment's queries put on each segment's keys.

# %%
checkpoint = pick_attention_run(runs)
if checkpoint is None:
    print("no iace_* run with a checkpoint under", OUTPUTS)
else:
    attention = attention_for_run(checkpoint)
    fig = attention_figure(attention)

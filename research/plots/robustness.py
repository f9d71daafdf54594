"""The robustness figure: per condition, SR (95% Wilson interval) and CE of every model at each level, the
nominal condition first; from the summary of the suite's trial rows (`research.evaluate.robustness.summarize`)."""

from __future__ import annotations

import math
import pathlib
from typing import Sequence

import numpy as np

from research.evaluate.conditions import CONDITIONS, NOMINAL
from research.plots import style

COLUMNS = 4  # conditions side by side


def plot_suite(summary: Sequence[dict], path: str | pathlib.Path, source: str) -> pathlib.Path:
    """Write `path`.png and .pdf: for each condition a panel of SR (%) over one of CE (mm) against its levels."""
    models = list(dict.fromkeys(s["model"] for s in summary))
    colours = style.model_colours(models)
    conditions = list(dict.fromkeys(s["condition"] for s in summary if s["condition"] != NOMINAL.condition))
    cols = min(COLUMNS, max(1, len(conditions)))
    blocks = max(1, math.ceil(len(conditions) / cols))
    fig, axes = style.figure(height=3.2 * blocks, width=1.3 * cols * style.COLUMN_WIDTH / 2, ncols=cols,
                             nrows=2 * blocks)
    axes = np.asarray(axes).reshape(2 * blocks, cols)
    by_key = {(s["model"], s["condition"], s["level"]): s for s in summary}
    for index in range(blocks * cols):
        sr_ax, ce_ax = axes[2 * (index // cols), index % cols], axes[2 * (index // cols) + 1, index % cols]
        if index >= len(conditions):
            sr_ax.set_axis_off()
            ce_ax.set_axis_off()
            continue
        name = conditions[index]
        labels = [NOMINAL.label] + list(dict.fromkeys(s["level"] for s in summary if s["condition"] == name))
        x = np.arange(len(labels))
        for k, model in enumerate(models):
            shown = [(i, by_key.get((model, NOMINAL.condition if i == 0 else name, label)))
                     for i, label in enumerate(labels)]
            shown = [(i, s) for i, s in shown if s is not None]
            if not shown:
                continue
            xs = x[[i for i, _ in shown]] + 0.08 * (k - (len(models) - 1) / 2)
            sr = np.array([100 * s["sr"] for _, s in shown])
            err = np.array([[100 * (s["sr"] - s["sr_lo"]), 100 * (s["sr_hi"] - s["sr"])] for _, s in shown]).T
            colour = colours[model]
            label = style.MODEL_LABELS.get(model, model)
            sr_ax.errorbar(xs, sr, yerr=err, marker="o", ms=3, capsize=2, color=colour, label=label)
            ce_ax.errorbar(xs, [s["ce_median_mm"] for _, s in shown], yerr=style.quartile_bars([s for _, s in shown]),
                           marker="o", ms=3, capsize=2, color=colour, label=label)
        sr_ax.set_title(name)
        sr_ax.set_ylim(-3, 103)
        sr_ax.set_ylabel("SR (%)")
        ce_ax.set_ylabel("CE, median (mm)")
        ce_ax.set_xlabel(CONDITIONS[name].axis)
        for ax in (sr_ax, ce_ax):
            ax.set_xticks(x)
            ax.set_xticklabels(labels, rotation=25, ha="right")
            ax.set_xlim(-0.5, len(labels) - 0.5)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:  # beside the panels, so that it covers no point
        fig.legend(handles, labels, loc="outside lower center", ncols=len(labels), fontsize=7)
    fig.suptitle("Closed-loop SR (95% Wilson) and CE (median, quartiles) per condition; nominal first", fontsize=8)
    return style.save(fig, path, source)

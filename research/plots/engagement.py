"""Engagement figures: where each trial's bit tip ended on the screw head, and SR vs tolerance.

`plot_engagement`: top row, per screw: final tip offsets across the slot (x) and along it (y), mm, coloured
by success, with the tolerant capture region (blade overlaps the slot) and the strict one (blade fits between
the slot edges). Bottom row: SR as a function of a radial tolerance, per model, with the two
across-the-slot bounds marked.
`sr_vs_tolerance`: one panel per model, SR against the radial lateral tolerance per screw, with the capture
bound (n + b)/2 and, where the paper's SR is below 100%, the tolerance its Table II implies.
Both read the trial rows that `research.evaluate.runner` wrote (a trial that did not converge fails at any
tolerance, `research.evaluate.stats.success_curve`).
"""

from __future__ import annotations

import pathlib
from typing import Sequence

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle

from research import paper
from research.evaluate.engagement import Bit
from research.evaluate.stats import success_curve
from research.plots import style


def plot_engagement(rows: Sequence[dict], bits: dict[int, Bit], path: str | pathlib.Path, source: str) -> pathlib.Path:
    """Write the figure to `path` (.png and .pdf); `bits` maps screw size to its slot/blade geometry."""
    screws = sorted(bits, reverse=True)  # M8, M6, M4 as in the paper
    fig, axes = style.figure(height=4.2, width=2 * style.COLUMN_WIDTH, ncols=len(screws), nrows=2)
    axes = np.asarray(axes).reshape(2, len(screws))
    models = list(dict.fromkeys(r["model"] for r in rows))
    for col, size in enumerate(screws):
        bit = bits[size]
        mine = [r for r in rows if int(r["screw"]) == size]
        _offsets_panel(axes[0, col], mine, bit, f"M{size}")
        _curve_panel(axes[1, col], mine, bit, models)
    axes[0, 0].legend(loc="upper left", fontsize=6)
    axes[1, 0].legend(loc="lower right", fontsize=6)
    return style.save(fig, path, source)


def _offsets_panel(ax, rows: Sequence[dict], bit: Bit, title: str) -> None:
    mm = 1e3
    along = bit.along_bound * mm
    for bound, label, colour in ((bit.perpendicular_bound, "capture (n+b)/2", "#1b6ca8"),
                                 (bit.strict_bound, "strict (n-b)/2", "#b2403a")):
        ax.add_patch(Rectangle((-bound * mm, -along), 2 * bound * mm, 2 * along, fill=False, lw=1,
                               ec=colour, label=label))
    for ok, marker, label in ((True, "o", "success"), (False, "x", "failure")):
        pick = [r for r in rows if bool(r["success"]) == ok]
        ax.scatter([float(r["perpendicular_mm"]) for r in pick], [float(r["along_mm"]) for r in pick],
                   s=8, marker=marker, c="#5c9e3f" if ok else "#b2403a", label=label, lw=0.8)
    limit = max(2.0 * bit.perpendicular_bound * mm, along * 1.3)
    ax.set(xlim=(-limit, limit), ylim=(-limit, limit), aspect="equal", title=title,
           xlabel="across the slot (mm)", ylabel="along the slot (mm)")


def _curve_panel(ax, rows: Sequence[dict], bit: Bit, models: Sequence[str]) -> None:
    tolerances = np.linspace(0.0, 3.0, 301)
    colours = style.model_colours(models)
    for model in models:
        mine = [r for r in rows if r["model"] == model]
        if mine:
            ax.plot(tolerances, 100 * success_curve(mine, tolerances), label=style.MODEL_LABELS.get(model, model),
                    color=colours[model])
    ax.axvline(bit.perpendicular_bound * 1e3, color="#1b6ca8", ls="--", lw=0.8)
    ax.axvline(bit.strict_bound * 1e3, color="#b2403a", ls="--", lw=0.8)
    ax.set(xlabel="radial tolerance (mm)", ylabel="SR (%)", ylim=(-2, 102))


def sr_vs_tolerance(rows: Sequence[dict], bits: dict[int, Bit], path: str | pathlib.Path, source: str,
                    max_tolerance_mm: float = 5.0) -> pathlib.Path:
    """Write `path` (.png and .pdf): per model, SR (%) against the radial lateral tolerance (mm) per screw; dashed:
    the capture bound across the slot (n + b)/2; a diamond at the paper's SR and the tolerance on its CE that SR
    implies if the CE were normal (`paper.implied_tolerance_mm`; none where the paper's SR is 100%)."""
    models = list(dict.fromkeys(r["model"] for r in rows))
    screws = sorted(bits, reverse=True)  # M8, M6, M4 as in the paper
    colours = {size: style.HEAD_COLOURS[i] for i, size in enumerate(screws)}
    fig, axes = style.figure(height=2.5, width=max(len(models), 2) * style.COLUMN_WIDTH * 0.6, ncols=len(models))
    axes = np.atleast_1d(axes)
    tolerances = np.linspace(0.0, max_tolerance_mm, 501)
    for ax, model in zip(axes, models):
        for size in screws:
            mine = [r for r in rows if r["model"] == model and int(r["screw"]) == size]
            if mine:
                ax.plot(tolerances, 100 * success_curve(mine, tolerances), color=colours[size])
            ax.axvline(bits[size].perpendicular_bound * 1e3, color=colours[size], ls="--", lw=0.8)
            implied = paper.implied_tolerance_mm(model, f"M{size}")
            if implied is not None:
                ax.plot([implied], [paper.TABLE2[model][f"M{size}"][0]], marker="D", ms=4, color=colours[size])
        ax.set(xlabel="radial lateral tolerance (mm)", ylabel="SR (%)", ylim=(-2, 102), xlim=(0, max_tolerance_mm),
               title=style.MODEL_LABELS.get(model, model))
    handles = [Line2D([], [], color=colours[size], label=f"M{size}") for size in screws] + [
        Line2D([], [], color="0.4", ls="--", lw=0.8, label="capture bound (n+b)/2"),
        Line2D([], [], color="0.4", marker="D", ms=4, ls="none", label="paper SR at its implied tolerance (CE ~ normal)")]
    fig.legend(handles=handles, loc="outside upper center", ncols=len(handles) if len(models) >= 3 else 2, fontsize=6)
    return style.save(fig, path, source)

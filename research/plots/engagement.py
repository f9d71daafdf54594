"""Engagement figure: where each trial's bit tip ended on the screw head, and SR vs tolerance.

Top row, per screw: final tip offsets across the slot (x) and along it (y), mm, coloured by success,
with the tolerant capture region (blade overlaps the slot) and the strict one (blade fits between the
slot edges). Bottom row: SR as a function of a radial tolerance, per model, with the two
across-the-slot bounds marked. Reads the trial rows that `research.evaluate.runner` wrote.
"""

from __future__ import annotations

import pathlib
from typing import Sequence

import numpy as np
from matplotlib.patches import Rectangle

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
    for model in models:
        mine = [r for r in rows if r["model"] == model]
        if mine:
            ax.plot(tolerances, 100 * success_curve(mine, tolerances), label=style.MODEL_LABELS.get(model, model),
                    color=style.PALETTE.get(model))
    ax.axvline(bit.perpendicular_bound * 1e3, color="#1b6ca8", ls="--", lw=0.8)
    ax.axvline(bit.strict_bound * 1e3, color="#b2403a", ls="--", lw=0.8)
    ax.set(xlabel="radial tolerance (mm)", ylabel="SR (%)", ylim=(-2, 102))

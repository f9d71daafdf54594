"""One look for every figure: IEEE single-column size, one palette, PNG and PDF side by side."""

from __future__ import annotations

import itertools
import pathlib
from typing import Sequence

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter, NullFormatter  # noqa: E402

COLUMN_WIDTH = 3.5  # inches, one IEEE column
PALETTE = {"det_mph": "#1b6ca8", "det_sph": "#e3872d", "resnet_mlp": "#5c9e3f", "oracle": "#7f7f7f"}
HEAD_COLOURS = ["#1b6ca8", "#e3872d", "#5c9e3f", "#b2403a", "#8c6bb1", "#7f7f7f"]
MODEL_LABELS = {"det_mph": "DET-MPH", "det_sph": "DET-SPH", "resnet_mlp": "ResNet18+MLP", "oracle": "oracle"}

plt.rcParams.update({
    "font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.2, "axes.grid": True,
    "grid.alpha": 0.3, "savefig.dpi": 200, "figure.dpi": 100,
})


def model_colours(models: Sequence[str]) -> dict[str, str]:
    """One colour per model of a figure: the palette's for the named networks; for other labels (two trainings of
    one network, e.g. `--labels fovea192 fovea192_nobench`) the head colours that no named model of the figure takes,
    in turn."""
    names = list(dict.fromkeys(models))
    others = itertools.cycle([c for c in HEAD_COLOURS if c not in {PALETTE[m] for m in names if m in PALETTE}])
    return {m: PALETTE[m] if m in PALETTE else next(others) for m in names}


def figure(height: float = 2.4, width: float = COLUMN_WIDTH, ncols: int = 1, nrows: int = 1):
    """A figure sized for a paper column (inches)."""
    return plt.subplots(nrows, ncols, figsize=(width, height), constrained_layout=True)


def plain_log_ticks(fig) -> None:
    """Label every log-scaled axis of `fig` with plain numbers (0.5, 2, 300), not powers of ten: the decades,
    and where an axis spans less than two decades also the ticks at 2, 3 and 5 times a power of ten."""
    plain = FuncFormatter(lambda value, _: f"{value:g}")
    for ax in fig.axes:
        for axis, scale in ((ax.xaxis, ax.get_xscale()), (ax.yaxis, ax.get_yscale())):
            if scale == "log":
                axis.set_major_formatter(plain)
                axis.set_minor_formatter(FuncFormatter(_minor_label) if _decades(axis) < 2 else NullFormatter())


def _minor_label(value: float, _) -> str:
    """A minor log tick's label: the plain number at 2, 3 and 5 times a power of ten, else none."""
    return f"{value:g}" if value > 0 and round(value / 10 ** np.floor(np.log10(value)), 6) in (2, 3, 5) else ""


def _decades(axis) -> float:
    """How many powers of ten the axis spans."""
    low, high = sorted(axis.get_view_interval())
    return float(np.log10(high / low)) if low > 0 else float("inf")


def quartile_bars(summaries: Sequence[dict]) -> np.ndarray:
    """(2, n) error bars from each summary's CE median down to its first quartile and up to its third (mm)."""
    median = np.array([float(s["ce_median_mm"]) for s in summaries])
    return np.stack([median - [float(s["ce_q25_mm"]) for s in summaries],
                     [float(s["ce_q75_mm"]) for s in summaries] - median]).reshape(2, -1)


def save(fig, path: str | pathlib.Path, source: str) -> pathlib.Path:
    """Write `path`.png and `path`.pdf (log axes labelled in plain numbers); `source` (the command that made it)
    goes into the metadata."""
    plain_log_ticks(fig)
    path = pathlib.Path(path).with_suffix("")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path.with_suffix(".png"), metadata={"Software": source})
    fig.savefig(path.with_suffix(".pdf"), metadata={"Creator": source})
    plt.close(fig)
    return path.with_suffix(".png")

"""One look for every figure: IEEE single-column size, one palette, PNG and PDF side by side."""

from __future__ import annotations

import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLUMN_WIDTH = 3.5  # inches, one IEEE column
PALETTE = {"det_mph": "#1b6ca8", "det_sph": "#e3872d", "resnet_mlp": "#5c9e3f", "oracle": "#7f7f7f"}
HEAD_COLOURS = ["#1b6ca8", "#e3872d", "#5c9e3f", "#b2403a", "#8c6bb1", "#7f7f7f"]
MODEL_LABELS = {"det_mph": "DET-MPH", "det_sph": "DET-SPH", "resnet_mlp": "ResNet18+MLP", "oracle": "oracle"}

plt.rcParams.update({
    "font.size": 8, "axes.titlesize": 8, "axes.labelsize": 8, "legend.fontsize": 7,
    "xtick.labelsize": 7, "ytick.labelsize": 7, "lines.linewidth": 1.2, "axes.grid": True,
    "grid.alpha": 0.3, "savefig.dpi": 200, "figure.dpi": 100,
})


def figure(height: float = 2.4, width: float = COLUMN_WIDTH, ncols: int = 1, nrows: int = 1):
    """A figure sized for a paper column (inches)."""
    return plt.subplots(nrows, ncols, figsize=(width, height), constrained_layout=True)


def save(fig, path: str | pathlib.Path, source: str) -> pathlib.Path:
    """Write `path`.png and `path`.pdf; `source` (the command that made it) goes into the metadata."""
    path = pathlib.Path(path).with_suffix("")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path.with_suffix(".png"), metadata={"Software": source})
    fig.savefig(path.with_suffix(".pdf"), metadata={"Creator": source})
    plt.close(fig)
    return path.with_suffix(".png")

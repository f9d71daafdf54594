"""Dataset overview: distances per head band, example views per band, label error vs distance."""

from __future__ import annotations

import pathlib

import numpy as np

from research.data.dataset import Dataset
from research.plots.style import HEAD_COLOURS, figure, save

BANDS_MM = (0, 16, 32, 64, 128)


def label_error_stats(ds: Dataset) -> dict[str, dict[str, float]]:
    """|label - true_offset| (mm): median, p95 and max, for |d| < 16 mm and for all samples."""
    label, truth = ds.array("label"), ds.array("true_offset")
    err = np.linalg.norm(label - truth, axis=1) * 1e3
    close = np.linalg.norm(label, axis=1) < 0.016
    out = {}
    for name, sel in (("close_16mm", close), ("all", np.ones_like(close))):
        e = err[sel]
        out[name] = {"n": int(sel.sum()), "median_mm": float(np.median(e)), "p95_mm": float(np.percentile(e, 95)),
                     "max_mm": float(e.max())}
    return out


def dataset_overview(path: pathlib.Path, out: pathlib.Path, source: str) -> pathlib.Path:
    ds = Dataset.open(path)
    label, truth = ds.array("label"), ds.array("true_offset")
    dist = np.linalg.norm(label, axis=1) * 1e3
    err = np.linalg.norm(label - truth, axis=1) * 1e3
    fig, axes = figure(5.6, width=7.16, nrows=3, ncols=4)
    # Row 1: distance histogram coloured by band, label error vs distance.
    ax = axes[0, 0]
    for b in range(len(BANDS_MM) - 1):
        sel = (dist >= BANDS_MM[b]) & (dist < BANDS_MM[b + 1])
        ax.hist(dist[sel], bins=np.arange(BANDS_MM[b], BANDS_MM[b + 1] + 1, 4), color=HEAD_COLOURS[b],
                label=f"Head{b + 1}: {sel.sum()}")
    ax.hist(dist[dist >= BANDS_MM[-1]], bins=np.arange(128, 160, 4), color="0.5", label=f">128: {(dist >= 128).sum()}")
    ax.set(xlabel="|d| (mm)", ylabel="samples", title=f"{len(ds)} samples, {len(np.unique(ds.array('group')))} groups")
    ax.legend(fontsize=5)
    ax = axes[0, 1]
    ax.scatter(dist, err, s=2, alpha=0.4)
    ax.set(xlabel="|d| (mm)", ylabel="|label - truth| (mm)", title="label error")
    stats = label_error_stats(ds)
    text = "\n".join(f"{k}: med {v['median_mm']:.2f}, p95 {v['p95_mm']:.2f}, max {v['max_mm']:.2f}" for k, v in stats.items())
    axes[0, 2].axis("off")
    axes[0, 2].text(0, 0.5, "label error (mm)\n" + text, fontsize=6, va="center")
    axes[0, 3].axis("off")
    # Rows 2-3: one example per band, head and torso views.
    for b in range(len(BANDS_MM) - 1):
        sel = np.flatnonzero((dist >= BANDS_MM[b]) & (dist < BANDS_MM[b + 1]))
        for row, cam in ((1, "images/head"), (2, "images/torso")):
            ax = axes[row, b]
            ax.axis("off")
            if len(sel):
                i = int(sel[len(sel) // 2])
                ax.imshow(ds._file[cam][i])
                ax.set_title(f"{cam.split('/')[1]}, |d|={dist[i]:.0f} mm, M{ds.array('screw')[i]}", fontsize=6)
    return save(fig, out, source)

"""A tiny dataset file in the real format, for tests of readers and trainers."""

from __future__ import annotations

import json
import os
import pathlib

import numpy as np

from research.data.dataset import DatasetWriter


def write_synthetic(path: str | os.PathLike, groups: int = 4, points: int = 8, height: int = 24, width: int = 32,
                    seed: int = 0) -> pathlib.Path:
    """A tiny dataset in the real format, for tests of readers and trainers.

    Images are rendered procedurally: a bright dot (the 'tip') displaced from a dark dot (the 'screw') in
    proportion to the label, so that a network can learn the offset from pixels.
    """
    rng = np.random.default_rng(seed)
    attrs = {"config_yaml": "synthetic: true\n", "seed": seed, "provenance_json": json.dumps({"synthetic": True}),
             "nominal_mjcf": "", "ee_frame": "ee", "preprocessing": "synthetic", "groups_total": groups}
    writer = DatasetWriter(path, height, width, attrs)
    for g in range(groups):
        labels = rng.normal(0, 0.03, (points, 3)).astype(np.float32)
        labels[0] = 0
        head = np.zeros((points, height, width, 3), np.uint8)
        torso = np.zeros_like(head)
        for i, d in enumerate(labels):
            for img, axes in ((head, (0, 1)), (torso, (0, 2))):
                cy, cx = height // 2, width // 2
                img[i, cy - 1:cy + 1, cx - 1:cx + 1] = 60
                ty = int(np.clip(cy + d[axes[1]] * height * 4, 0, height - 2))
                tx = int(np.clip(cx + d[axes[0]] * width * 4, 0, width - 2))
                img[i, ty:ty + 2, tx:tx + 2] = 255
        split = 0 if g < max(groups - 2, 1) else (1 if g == groups - 2 else 2)
        q = rng.normal(0, 0.5, (points, 7))
        writer.append_group({
            "images/head": head, "images/torso": torso,
            "head_angles": rng.normal(0, 0.1, (points, 2)), "q_arm": q, "q_arm_bench": np.repeat(q[:1], points, 0),
            "label": labels, "true_offset": labels, "group": np.full(points, g), "screw": np.full(points, 4 + 2 * (g % 3)),
            "split": np.full(points, split),
        })
    return writer.finish()

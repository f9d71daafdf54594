"""Where the data points of a measurement group go: distances per head band, directions above the screw."""

from __future__ import annotations

import numpy as np

from research.data.config import DataConfig


def sample_distances(cfg: DataConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """`n` tool-to-target distances (m): equal shares of the bands in `cfg.band_edges`, uniform inside
    each, plus `cfg.beyond_fraction` uniform between the last edge and `cfg.max_distance`."""
    edges = np.asarray(cfg.band_edges)
    beyond = rng.random(n) < cfg.beyond_fraction
    band = rng.integers(0, len(edges) - 1, n)
    low = np.where(beyond, edges[-1], edges[band])
    high = np.where(beyond, cfg.max_distance, edges[band + 1])
    return low + (high - low) * rng.random(n)


def sample_directions(rng: np.random.Generator, n: int) -> np.ndarray:
    """`n` unit vectors uniform on the upper hemisphere (z >= 0, torso frame): the tool stays above the head."""
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2])
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def sample_offsets(cfg: DataConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """`n` tool displacements from the benchmark (m, torso frame)."""
    return sample_distances(cfg, rng, n)[:, None] * sample_directions(rng, n)


def assign_splits(cfg: DataConfig, rng: np.random.Generator, groups: int) -> np.ndarray:
    """Split id (0 train, 1 val, 2 test) of each group: whole groups, seeded, fractions as configured."""
    order = rng.permutation(groups)
    n_val = int(round(cfg.val_fraction * groups))
    n_test = int(round(cfg.test_fraction * groups))
    split = np.zeros(groups, np.uint8)
    split[order[:n_val]] = 1
    split[order[n_val:n_val + n_test]] = 2
    return split

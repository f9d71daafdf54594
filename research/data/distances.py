"""Where the data points of a measurement group go: distances per head band, directions above the screw
(or, with `data.beside_head`, also beside its head down to the plate)."""

from __future__ import annotations

import numpy as np

from research.data.config import DataConfig

BEYOND = -1  # band index of the few points beyond the last band edge


def sample_bands(cfg: DataConfig, rng: np.random.Generator, n: int) -> np.ndarray:
    """Band index of each of `n` points: equal shares of the bands of `cfg.band_edges`, and BEYOND with
    probability `cfg.beyond_fraction`."""
    band = rng.integers(0, len(cfg.band_edges) - 1, n)
    return np.where(rng.random(n) < cfg.beyond_fraction, BEYOND, band)


def sample_in_bands(cfg: DataConfig, rng: np.random.Generator, bands: np.ndarray) -> np.ndarray:
    """One distance (m) per band index, uniform inside the band (BEYOND: last edge to `cfg.max_distance`)."""
    edges = np.asarray(cfg.band_edges)
    low = np.where(bands == BEYOND, edges[-1], edges[np.maximum(bands, 0)])
    high = np.where(bands == BEYOND, cfg.max_distance, edges[np.maximum(bands, 0) + 1])
    return low + (high - low) * rng.random(len(bands))


def sample_directions(rng: np.random.Generator, n: int) -> np.ndarray:
    """`n` unit vectors uniform on the upper hemisphere (z >= 0, torso frame): the tool stays above the head."""
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2])
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def sample_zone_directions(rng: np.random.Generator, min_z: np.ndarray) -> np.ndarray:
    """One unit vector per entry of `min_z` (each in [-1, 1]), uniform on the part of the sphere with
    z >= min_z (torso frame; by Archimedes, z uniform on [min_z, 1] and the azimuth uniform)."""
    min_z = np.asarray(min_z, float)
    z = min_z + (1 - min_z) * rng.random(len(min_z))
    azimuth = 2 * np.pi * rng.random(len(min_z))
    r = np.sqrt(np.clip(1 - z**2, 0, None))
    return np.stack([r * np.cos(azimuth), r * np.sin(azimuth), z], axis=1)


def assign_splits(cfg: DataConfig, rng: np.random.Generator, groups: int) -> np.ndarray:
    """Split id (0 train, 1 val, 2 test) of each group: whole groups, seeded, fractions as configured."""
    order = rng.permutation(groups)
    n_val = int(round(cfg.val_fraction * groups))
    n_test = int(round(cfg.test_fraction * groups))
    split = np.zeros(groups, np.uint8)
    split[order[:n_val]] = 1
    split[order[n_val:n_val + n_test]] = 2
    return split

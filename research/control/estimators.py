"""Estimators: what turns the two camera views and the head angles into the tool-to-target offset.

The interface (docs/interfaces.md) is a callable
    estimator(head uint8[B,H,W,3], torso uint8[B,H,W,3], head_angles float32[B,2], true_offset float[B,3])
        -> float[B,3]   (metres, torso frame, tool tip minus slot centre)
Networks ignore `true_offset`; the oracle uses only it. `uses_images` tells the closed loop whether it
must render the views at all (the oracle's loop skips rendering and passes empty arrays).
"""

from __future__ import annotations

import pathlib
from typing import Callable, Protocol

import numpy as np


class Estimator(Protocol):
    uses_images: bool

    def __call__(self, head: np.ndarray, torso: np.ndarray, head_angles: np.ndarray,
                 true_offset: np.ndarray) -> np.ndarray: ...


EstimatorFactory = Callable[[int], Estimator]  # called once per worker process with the worker's index


class OracleEstimator:
    """The true offset plus optional isotropic Gaussian noise of std `noise` m (its own seed)."""

    uses_images = False

    def __init__(self, noise: float = 0.0, seed: int = 0) -> None:
        if noise < 0:
            raise ValueError(f"oracle noise must be >= 0, got {noise}")
        self.noise = noise
        self.rng = np.random.default_rng(seed)

    def __call__(self, head, torso, head_angles, true_offset) -> np.ndarray:
        true_offset = np.asarray(true_offset, dtype=float)
        if self.noise == 0:
            return true_offset.copy()
        return true_offset + self.rng.normal(0.0, self.noise, true_offset.shape)


class NetworkEstimator:
    """A trained network (`research.train.predictor.Predictor`) loaded from its run directory."""

    uses_images = True

    def __init__(self, run_dir: str | pathlib.Path) -> None:
        from research.train.predictor import Predictor  # imports jax: only when a network is used

        self.predictor = Predictor.load(run_dir)

    def __call__(self, head, torso, head_angles, true_offset) -> np.ndarray:
        out = np.asarray(self.predictor(head, torso, np.asarray(head_angles, dtype=np.float32)), dtype=float)
        if out.shape != (len(head), 3):
            raise ValueError(f"predictor returned shape {out.shape}, expected ({len(head)}, 3)")
        return out


def make_oracle(noise: float, seed: int, worker: int) -> OracleEstimator:
    """An oracle factory (partial over noise and seed): each worker draws its own noise stream."""
    return OracleEstimator(noise, seed + worker)


def make_network(run_dir: str, worker: int) -> NetworkEstimator:
    """A network factory (partial over run_dir): each worker loads the predictor once."""
    return NetworkEstimator(run_dir)

"""Estimators: what turns the two camera views and the head angles into the tool-to-target offset.

The interface is a callable
    estimator(head uint8[B,H,W,3], torso uint8[B,H,W,3], head_angles float32[B,2], true_offset float[B,3],
              fovea: {'fovea_head', 'fovea_torso' uint8[B,S,S,3], 'fovea_centre' float32[B,4]} or None)
        -> Estimate
whose `offset` (B, 3) is what the servo follows (metres, torso frame, tool tip minus slot centre). A network
with perception heads also says which head it chose and every head's confidence and offset, so that a stop
can be traced to the head that caused it; the oracle has no heads and leaves those fields None. Networks
ignore `true_offset`; the oracle uses only it. `uses_images` tells the closed loop whether it must render
the views at all (the oracle's loop skips rendering and passes empty arrays).

The controller (`research.control`) takes offsets only; estimators live here, with the evaluation.
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from typing import Callable, Protocol

import numpy as np


@dataclass(frozen=True)
class Estimate:
    """One estimator call's answer for a batch of B trials, or (`trial(k)`) for one trial without the B axis.

    offset: (B, 3) m, tool tip minus slot centre, torso frame: what the servo follows.
    head: (B,) index of the head whose offset is `offset` (0 = Head1, the closest-range band; None: no heads).
    confidence: (B, n_h) each head's confidence (softmax over the heads; None: no heads).
    offset_heads: (B, n_h, 3) m, every head's offset (None: no heads).
    """

    offset: np.ndarray
    head: np.ndarray | None = None
    confidence: np.ndarray | None = None
    offset_heads: np.ndarray | None = None

    def check(self, batch: int) -> None:
        """Raise ValueError unless the fields have the shapes of a batch of `batch` trials."""
        if np.shape(self.offset) != (batch, 3):
            raise ValueError(f"estimator returned offsets of shape {np.shape(self.offset)}, expected ({batch}, 3)")
        heads = (self.head, self.confidence, self.offset_heads)
        if all(h is None for h in heads):
            return
        if any(h is None for h in heads):
            raise ValueError("an estimate with heads needs head, confidence and offset_heads together")
        n = np.shape(self.confidence)[-1]
        if np.shape(self.head) != (batch,) or np.shape(self.confidence) != (batch, n) \
                or np.shape(self.offset_heads) != (batch, n, 3):
            raise ValueError(f"estimator returned head {np.shape(self.head)}, confidence {np.shape(self.confidence)}, "
                             f"offset_heads {np.shape(self.offset_heads)}; expected ({batch},), ({batch}, n_h), "
                             f"({batch}, n_h, 3)")

    def trial(self, k: int) -> "Estimate":
        """Trial k's estimate: offset (3,), head (), confidence (n_h,), offset_heads (n_h, 3)."""
        pick = (lambda a: None if a is None else np.asarray(a)[k])
        return Estimate(np.asarray(self.offset, dtype=float)[k], pick(self.head), pick(self.confidence),
                        pick(self.offset_heads))


def head_columns(estimate: Estimate) -> dict[str, float | int | str]:
    """The trajectory columns of one trial's estimate: `chosen_head` (1 = Head1, as in Fig. 5), then per head k
    `confidence_h{k}` and `offset_h{k}_{x,y,z}_mm` (torso frame). An estimate without heads (the oracle) gives
    `chosen_head` empty and no per-head columns."""
    if estimate.head is None:
        return {"chosen_head": ""}
    out: dict[str, float | int | str] = {"chosen_head": int(estimate.head) + 1}
    for k, (confidence, offset) in enumerate(zip(estimate.confidence, estimate.offset_heads), start=1):
        out[f"confidence_h{k}"] = float(confidence)
        out.update({f"offset_h{k}_{a}_mm": float(v) * 1e3 for a, v in zip("xyz", offset)})
    return out


class Estimator(Protocol):
    uses_images: bool

    def __call__(self, head: np.ndarray, torso: np.ndarray, head_angles: np.ndarray,
                 true_offset: np.ndarray, fovea: dict | None = None) -> Estimate: ...


# Called once per worker process with the worker's index; the estimators it returns answer alike whatever the index
# and keep no state between calls (research.evaluate.runner.worker_estimator reuses one over shares and calls).
EstimatorFactory = Callable[[int], Estimator]


class OracleEstimator:
    """The true offset plus optional isotropic Gaussian noise of std `noise` m; no heads.

    The noise of a row is drawn from a stream keyed by `seed` and the row's true offset (its bytes), so the
    oracle, like a network, answers a trial's observation the same whichever trials share its call, in whatever
    order and on whichever worker: batching and workers change no trial, and a replayed stopping rule
    (`research.evaluate.stopping`) equals a run of it. A trial's true offset never repeats bit for bit, so its
    estimates' noise is independent from one estimate to the next."""

    uses_images = False

    def __init__(self, noise: float = 0.0, seed: int = 0) -> None:
        if noise < 0:
            raise ValueError(f"oracle noise must be >= 0, got {noise}")
        self.noise = noise
        self.seed = seed

    def __call__(self, head, torso, head_angles, true_offset, fovea=None) -> Estimate:
        true_offset = np.asarray(true_offset, dtype=float)
        if self.noise == 0:
            return Estimate(true_offset.copy())
        noise = [np.random.default_rng([self.seed, *np.frombuffer(row.tobytes(), np.uint32)]).normal(0.0, self.noise, 3)
                 for row in true_offset.reshape(-1, 3)]
        return Estimate(true_offset + np.reshape(noise, true_offset.shape))


class NetworkEstimator:
    """A trained network (`research.train.predictor.Predictor`) loaded from its run directory: the most
    confident head's offset, with every head's confidence and offset."""

    uses_images = True

    def __init__(self, run_dir: str | pathlib.Path) -> None:
        from research.train.predictor import Predictor  # imports jax: only when a network is used

        self.predictor = Predictor.load(run_dir)

    def __call__(self, head, torso, head_angles, true_offset, fovea=None) -> Estimate:
        out = self.predictor.predict_full(head, torso, np.asarray(head_angles, dtype=np.float32), fovea)
        estimate = Estimate(np.asarray(out["offset"], dtype=float), np.asarray(out["head"], dtype=int),
                            np.asarray(out["confidence"], dtype=float), np.asarray(out["offset_heads"], dtype=float))
        estimate.check(len(head))
        return estimate


def make_oracle(noise: float, seed: int, worker: int) -> OracleEstimator:
    """An oracle factory (partial over noise and seed): every worker's oracle is the same function."""
    return OracleEstimator(noise, seed)


def make_network(run_dir: str, worker: int) -> NetworkEstimator:
    """A network factory (partial over run_dir): each worker loads the predictor once."""
    return NetworkEstimator(run_dir)

"""Safety limits of the servo, each enforced by construction (clip) rather than checked afterwards.

- an estimate that is NaN/inf or longer than the trained range is refused (the servo stops),
- the end-effector target and command stay inside a box around the screw,
- the end-effector speed and each joint's speed stay below their limits,
- joint commands stay inside the joint limits.
"""

from __future__ import annotations

import numpy as np


def estimate_problem(offset: np.ndarray, max_norm: float) -> str:
    """Why an estimated offset (3,) m must not be followed ('' when it may be)."""
    offset = np.asarray(offset, dtype=float)
    if offset.shape != (3,):
        return f"estimate_shape_{offset.shape}"
    if not np.all(np.isfinite(offset)):
        return "estimate_nan"
    if np.linalg.norm(offset) > max_norm:
        return "estimate_out_of_range"
    return ""


def clamp_to_box(point: np.ndarray, center: np.ndarray, half_size: float, floor: float) -> np.ndarray:
    """`point` (3,) clipped into the axis-aligned box around `center` (m): half side `half_size`, except
    that its bottom lies only `floor` below `center` (the tool may not go down into the fixture)."""
    return np.clip(point, center - np.array([half_size, half_size, floor]), center + half_size)


def limit_norm(vector: np.ndarray, max_norm: float) -> np.ndarray:
    """`vector` scaled down so that its Euclidean norm is at most `max_norm`."""
    norm = float(np.linalg.norm(vector))
    return vector if norm <= max_norm else vector * (max_norm / norm)


def limit_joint_step(q_new: np.ndarray, q_old: np.ndarray, max_step: float,
                     lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """`q_new` moved at most `max_step` rad per joint from `q_old`, inside [lower, upper] (rad)."""
    return np.clip(np.clip(q_new, q_old - max_step, q_old + max_step), lower, upper)

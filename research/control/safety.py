"""Safety limits of the servo, each enforced by construction (clip) rather than checked afterwards.

- an estimate that is NaN/inf or longer than the trained range is refused (the servo stops),
- the end-effector target and command stay inside a box around the screw, and estimates that keep asking to
  leave it through a side or the top while the command is already there stop the servo (`pinned_at_box`),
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


def pinned_at_box(wanted: np.ndarray, command: np.ndarray, center: np.ndarray, half_size: float,
                  tolerance: float) -> bool:
    """Whether `wanted` (3,), a target before `clamp_to_box`, lies beyond one of the box's four sides or its
    top and `command` (3,) is already on that face, within `tolerance` (m): the box then holds the arm where
    it is, as far from the screw as it may go. The floor does not count: held on it, the tool presses down,
    as it should on the slot."""
    low, high = center - half_size, center + half_size
    for axis in range(3):
        if wanted[axis] > high[axis] and command[axis] >= high[axis] - tolerance:
            return True
        if axis < 2 and wanted[axis] < low[axis] and command[axis] <= low[axis] + tolerance:
            return True
    return False


def limit_norm(vector: np.ndarray, max_norm: float) -> np.ndarray:
    """`vector` scaled down so that its Euclidean norm is at most `max_norm`."""
    norm = float(np.linalg.norm(vector))
    return vector if norm <= max_norm else vector * (max_norm / norm)


def limit_joint_step(q_new: np.ndarray, q_old: np.ndarray, max_step: float,
                     lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """`q_new` moved at most `max_step` rad per joint from `q_old`, inside [lower, upper] (rad)."""
    return np.clip(np.clip(q_new, q_old - max_step, q_old + max_step), lower, upper)

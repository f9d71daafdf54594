"""When has a training stopped improving? The plateau rule read from a run's validation curve.

A curve is the validation close-range error (mm, |d| < 16 mm) against training samples seen, one point per
validated epoch (metrics.jsonl). It has plateaued when the error at its end is less than `MIN_DROP` (5%) lower
than where the last `LAST_SHARE` (a quarter) of its samples began:

    (err(0.75 S) - err(S)) / err(0.75 S) < 0.05,   S = samples seen at the end,

with err(0.75 S) interpolated linearly between the two validated epochs around it. Under a schedule that decays
the learning rate to zero at the end (cosine), the last quarter holds the annealing drop, so the rule says
"more samples still pay" for any run whose anneal still gains 5%; a run that passes it under cosine has stopped
improving for that recipe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LAST_SHARE = 0.25  # the share of the samples at the curve's end that the rule looks at
MIN_DROP = 0.05  # the relative drop over them below which the curve has plateaued


@dataclass(frozen=True)
class Plateau:
    """The rule's reading of one curve."""

    samples: int  # S: samples seen at the curve's end
    start_error_mm: float  # err(0.75 S)
    end_error_mm: float  # err(S)
    drop: float  # (start - end) / start

    @property
    def plateaued(self) -> bool:
        return self.drop < MIN_DROP


def plateau(samples: np.ndarray, errors_mm: np.ndarray) -> Plateau:
    """The plateau rule on one curve: `samples` seen (increasing) and the validation error (mm) at each."""
    samples, errors = np.asarray(samples, float), np.asarray(errors_mm, float)
    if len(samples) < 2 or np.any(np.diff(samples) <= 0) or not np.all(np.isfinite(errors)):
        raise ValueError(f"a curve needs >= 2 points with increasing samples and finite errors, got "
                         f"{len(samples)} points")
    end = samples[-1]
    start = float(np.interp((1 - LAST_SHARE) * end, samples, errors))
    return Plateau(samples=int(end), start_error_mm=start, end_error_mm=float(errors[-1]),
                   drop=(start - float(errors[-1])) / start)

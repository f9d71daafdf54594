"""Eval config: closed-loop trials per screw, start distances, engagement criterion, parallelism."""

from __future__ import annotations

from dataclasses import dataclass

from research._validate import require


@dataclass
class EvalConfig:
    """Trials and the success criterion. Lengths in metres, angles in rad."""

    trials: int = 100  # per screw size
    start_min: float = 0.03  # the tool starts this far from the target ...
    start_max: float = 0.10  # ... up to this, m
    seed_offset: int = 1_000_000  # trial seeds start here: disjoint from every data seed
    blade_thickness_ratio: float = 0.8  # bit blade thickness b as a fraction of the slot width n
    max_tilt: float = 0.07  # tool tilt beyond this fails engagement, rad (~4 deg)
    workers: int = 2  # processes over which trials run
    estimator: str = "model"  # 'model' (the run's trained network), 'oracle', or 'oracle_noise'
    oracle_noise: float = 0.0  # std of noise added to the oracle's estimate, m

    def __post_init__(self) -> None:
        require(self.trials >= 1, "eval.trials", f"must be >= 1, got {self.trials}")
        require(0 < self.start_min <= self.start_max, "eval.start_min", "need 0 < start_min <= start_max")
        require(self.seed_offset >= 1000, "eval.seed_offset", "must be >= 1000")
        require(0 < self.blade_thickness_ratio <= 1, "eval.blade_thickness_ratio", "must be in (0, 1]")
        require(self.max_tilt > 0, "eval.max_tilt", "must be > 0")
        require(self.workers >= 1, "eval.workers", "must be >= 1")
        require(self.estimator in ("model", "oracle", "oracle_noise"), "eval.estimator",
                f"must be 'model', 'oracle' or 'oracle_noise', got {self.estimator!r}")
        require(self.oracle_noise >= 0, "eval.oracle_noise", "must be >= 0")

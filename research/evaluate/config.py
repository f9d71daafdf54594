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
    start_elevation: float = 0.3  # the start direction from the slot is at least this far above the head plane, rad
    start_in_view: bool = True  # redraw a start until tip and slot are in both network views, as every data point is
    tool_contacts: bool = True  # the bit and blade collide with screw head, fixture and bench (false: pass through)
    seed_offset: int = 1_000_000  # trial seeds start here: disjoint from every data seed
    # The bit for each screw (ISO 1207 slot width n and head diameter dk come from research.sim.world.ISO1207).
    blade_thickness_ratio: float = 0.8  # blade thickness b as a fraction of the slot width n
    blade_width_ratio: float = 0.8  # blade width W as a fraction of the head diameter dk
    max_tilt: float = 0.07  # tool tilt beyond this fails engagement, rad (~4 deg)
    workers: int = 2  # processes over which trials run (each steps its share in lockstep)
    batch: int = 25  # trials a worker steps in lockstep (one estimator call per tick for all of them)
    gif_trials: int = 3  # trials (screws taking turns) recorded into a GIF: both cameras and a side view (0: none)
    # Renderer of the closed loop's views: 'classic', 'warp', or empty for the one the data was made with
    # (data.renderer): a network is evaluated on the shading it was trained on (research/evaluate/views.py).
    renderer: str = ""
    estimator: str = "model"  # 'model' (the run's trained network) or 'oracle' (the true offset)
    oracle_noise: float = 0.0  # std of Gaussian noise added to the oracle's estimate per axis, m
    # Run every trial to control.time_limit and keep the whole runs in recording/ (trials.csv, trajectories.csv),
    # from which experiments/stop_rules.py replays any stopping rule; trials.csv is still the configured rule's
    # (replayed, research/evaluate/stopping.py). Costs the time of trials that would have stopped early.
    record_whole_trials: bool = False

    def __post_init__(self) -> None:
        require(self.trials >= 1, "eval.trials", f"must be >= 1, got {self.trials}")
        require(0 < self.start_min <= self.start_max, "eval.start_min", "need 0 < start_min <= start_max")
        require(self.seed_offset >= 1000, "eval.seed_offset", "must be >= 1000")
        require(0 <= self.start_elevation < 1.5, "eval.start_elevation", f"must be in [0, 1.5) rad, got {self.start_elevation}")
        require(0 < self.blade_thickness_ratio <= 1, "eval.blade_thickness_ratio", "must be in (0, 1]")
        require(0 < self.blade_width_ratio <= 1, "eval.blade_width_ratio", "must be in (0, 1]")
        require(self.batch >= 1, "eval.batch", f"must be >= 1, got {self.batch}")
        require(self.gif_trials >= 0, "eval.gif_trials", f"must be >= 0, got {self.gif_trials}")
        require(self.max_tilt > 0, "eval.max_tilt", "must be > 0")
        require(self.workers >= 1, "eval.workers", "must be >= 1")
        require(self.estimator in ("model", "oracle"), "eval.estimator",
                f"must be 'model' or 'oracle', got {self.estimator!r}")
        require(self.renderer in ("", "classic", "warp"), "eval.renderer",
                f"must be 'classic', 'warp' or empty (the data's renderer), got {self.renderer!r}")
        require(self.oracle_noise >= 0, "eval.oracle_noise", "must be >= 0")

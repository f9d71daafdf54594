"""One trial's identity (screw, seed), its bit, and its outcome as a CSV row.

Seeds: trial k of every screw and every model uses seed `eval.seed_offset + k` (paired comparisons);
the world of (seed, screw) is drawn from seed stream "eval" of the run seed, disjoint from the
"data" stream that generated the training groups, and the offset keeps the indices apart as well.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from research.control.servo import ServoLog
from research.evaluate.config import EvalConfig
from research.evaluate.engagement import Bit, LateralOffset, engages
from research.sim import world


@dataclass(frozen=True)
class TrialSpec:
    screw: int  # ISO size, mm (4, 6, 8)
    seed: int


def trial_specs(cfg: EvalConfig, screws: list[int]) -> list[TrialSpec]:
    """`cfg.trials` trials per screw, seeds seed_offset, seed_offset + 1, ... (the same for every model)."""
    return [TrialSpec(screw, cfg.seed_offset + k) for screw in screws for k in range(cfg.trials)]


def bit_for(screw: int, cfg: EvalConfig) -> Bit:
    """The bit used on screw M`screw`: blade thickness and width as fractions of slot width and head diameter."""
    iso = world.ISO1207[screw]
    return Bit(slot_width=iso.n, head_diameter=iso.dk, blade_thickness=cfg.blade_thickness_ratio * iso.n,
               blade_width=cfg.blade_width_ratio * iso.dk)


@dataclass
class TrialResult:
    """The CSV row of one trial. Lengths in mm, times in s, tilt in degrees."""

    model: str
    screw: int
    seed: int
    success: bool
    success_strict: bool
    ce_mm: float  # |tip - slot centre|, true geometry, at convergence (or at the stop)
    along_mm: float
    perpendicular_mm: float
    radial_mm: float
    height_mm: float
    tilt_deg: float
    start_mm: float  # |tip - slot centre| at the start
    steps: int  # 50 Hz control ticks run
    estimates: int  # 10 Hz estimates received
    time_s: float  # simulated time until convergence or stop
    reason: str  # 'converged', 'timeout', or the safety stop's reason
    ik_failures: int  # 50 Hz IK solves whose residual stayed above tolerance
    ik_worst_um: float  # largest IK position residual, micrometres

    def row(self) -> dict:
        return asdict(self)


def judge(model: str, spec: TrialSpec, offset: LateralOffset, ce: float, start: float, log: ServoLog,
          time_s: float, bit: Bit, max_tilt: float) -> TrialResult:
    """The outcome of a finished trial. Success needs convergence (or the time limit: the arm has then
    stopped where it is and is pushed down there); a safety stop is a failure."""
    pressed = log.status == "converged" or log.reason == "timeout"
    mm = 1e3
    return TrialResult(
        model=model, screw=spec.screw, seed=spec.seed,
        success=pressed and engages(offset, bit, max_tilt),
        success_strict=pressed and engages(offset, bit, max_tilt, strict=True),
        ce_mm=ce * mm, along_mm=offset.along * mm, perpendicular_mm=offset.perpendicular * mm,
        radial_mm=offset.radial * mm, height_mm=offset.height * mm, tilt_deg=float(np.degrees(offset.tilt)),
        start_mm=start * mm, steps=log.steps, estimates=log.estimates, time_s=time_s,
        reason="converged" if log.status == "converged" else log.reason, ik_failures=log.ik_failures,
        ik_worst_um=log.worst_ik_error * 1e6)

"""One trial's identity (screw, seed), its bit, its outcome as a CSV row, and the rule that judges it.

The rule (`succeeded`): a trial succeeds only if the servo converged (`control.converge_threshold` for
`control.converge_ticks` estimates) and the blade then engages the slot (`engagement.engages`). A trial that
reached `control.time_limit` (reason 'timeout') or stopped for safety fails, wherever the tip was.

Seeds: trial k of every screw and every model uses seed `eval.seed_offset + k` (paired comparisons);
the world of (seed, screw) is drawn from seed stream "eval" of the run seed, disjoint from the
"data" stream that generated the training groups, and the offset keeps the indices apart as well.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Sequence

import numpy as np

from research.control.servo import CONVERGED, ServoLog  # CONVERGED: also the row's `reason`
from research.evaluate.config import EvalConfig
from research.evaluate.engagement import Bit, LateralOffset, engages
from research.sim import world


@dataclass(frozen=True)
class TrialSpec:
    screw: int  # ISO size, mm (scene.screws)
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
    success: bool  # `succeeded`: converged and engages
    success_strict: bool  # converged and engages without touching a slot edge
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


STOP_FIELDS = ("time_s", "steps", "estimates", "ce_mm", "along_mm", "perpendicular_mm", "radial_mm", "height_mm",
               "tilt_deg", "ik_failures", "ik_worst_um")
"""The fields of a trial row that depend on when the servo stops. Each trajectory row records them as
`stop_<field>`: the row's values had the servo stopped on that estimate's arrival (`research.evaluate.stopping`
replays other stopping rules from them)."""


def succeeded(reason: str, engaged: bool) -> bool:
    """The protocol's rule: the servo converged and the blade then engages (a timeout or a safety stop fails)."""
    return reason == CONVERGED and engaged


def judge(model: str, spec: TrialSpec, offset: LateralOffset, ce: float, start: float, log: ServoLog,
          time_s: float, bit: Bit, max_tilt: float) -> TrialResult:
    """The outcome of a finished trial, judged by `succeeded`."""
    reason = CONVERGED if log.status == CONVERGED else log.reason
    mm = 1e3
    return TrialResult(
        model=model, screw=spec.screw, seed=spec.seed,
        success=succeeded(reason, engages(offset, bit, max_tilt)),
        success_strict=succeeded(reason, engages(offset, bit, max_tilt, strict=True)),
        ce_mm=ce * mm, along_mm=offset.along * mm, perpendicular_mm=offset.perpendicular * mm,
        radial_mm=offset.radial * mm, height_mm=offset.height * mm, tilt_deg=float(np.degrees(offset.tilt)),
        start_mm=start * mm, steps=log.steps, estimates=log.estimates, time_s=time_s,
        reason=reason, ik_failures=log.ik_failures, ik_worst_um=log.worst_ik_error * 1e6)


def engagement(row: dict, cfg: EvalConfig) -> tuple[bool, bool]:
    """Whether the blade engages (tolerant, strict) at a row's recorded geometry (along, perpendicular, height in
    mm, tilt in degrees) with the bit and tilt limit of `cfg`."""
    offset = LateralOffset(float(row["along_mm"]) * 1e-3, float(row["perpendicular_mm"]) * 1e-3,
                           float(row["height_mm"]) * 1e-3, float(np.radians(float(row["tilt_deg"]))))
    bit = bit_for(int(row["screw"]), cfg)
    return engages(offset, bit, cfg.max_tilt), engages(offset, bit, cfg.max_tilt, strict=True)


def rejudge(rows: Sequence[dict], cfg: EvalConfig) -> list[dict]:
    """Trial rows (as written, or read back by `stats.read_rows`) with success and success_strict judged again
    by `succeeded` from each row's recorded geometry (along, perpendicular, height, tilt) and reason, with the
    bit and tilt limit of `cfg`: every table applies the one rule, whichever code wrote the rows.

    A converged row's recorded success is its engagement under the bit it was judged with; if it disagrees with
    `cfg`'s, the rows were made with other eval.blade_thickness_ratio / blade_width_ratio / max_tilt, and
    ValueError names the row."""
    out = []
    for row in rows:
        engaged, engaged_strict = engagement(row, cfg)
        if row["reason"] == CONVERGED and (bool(row["success"]), bool(row["success_strict"])) != \
                (engaged, engaged_strict):
            raise ValueError(f"trial {row['model']} M{row['screw']} seed {row['seed']}: recorded success "
                             f"{row['success']}/{row['success_strict']} but its geometry engages "
                             f"{engaged}/{engaged_strict} under eval.blade_thickness_ratio={cfg.blade_thickness_ratio}, "
                             f"eval.blade_width_ratio={cfg.blade_width_ratio}, eval.max_tilt={cfg.max_tilt}: "
                             "the rows were made with another bit or tilt limit")
        out.append({**row, "success": succeeded(row["reason"], engaged),
                    "success_strict": succeeded(row["reason"], engaged_strict)})
    return out

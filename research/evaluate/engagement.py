"""Would the bit engage the slot when pushed down? A capture region from slot and blade geometry.

Geometry (all lengths in metres). The slotted cheese head (ISO 1207) has diameter dk and a straight
slot of width n running across the whole head. The flat bit has a blade of thickness b (< n) and
width W (< dk); its tip is tapered (ground to a wedge) and the hand holding the screwdriver is
compliant sideways. Let the tip's offset from the slot centre, projected on the head's top plane, be
split into  a (along the slot direction)  and  p (perpendicular to it, across the slot).

Why only the perpendicular offset matters across the slot: the blade spins while it is pressed on
the head, so whatever its angle at contact it sweeps through the slot's direction; at that instant
the blade is parallel to the slot and sits a distance |p| from the slot's centre line. The offset
along the slot moves the blade along the groove, which is open at both ends, so it does not prevent
the blade from dropping in; it only decides whether the blade still bears on the head.

- Across the slot (tolerant, the criterion): the blade drops in when its footprint overlaps the
  groove, |p| <= (n + b) / 2; the wedge tip then slides down the slot edge and the compliant hand lets
  the tool centre itself. (A MuJoCo press test with a rigid blade seats only within ~0.2 mm; real
  compliant hands capture far wider, which this region matches; see FACTS.md.)
- Across the slot (strict, reported beside it): the blade fits without touching an edge,
  |p| <= (n - b) / 2.
- Along the slot: the blade must land on the head, not beside it; its ends may overhang the rim by
  up to about one blade thickness before it tips off: |a| <= (dk - W) / 2 + b.
- Tilt: the tool axis within `max_tilt` of the screw axis (a tilted blade jams on one edge).

The SR-vs-tolerance curve asks instead: is the radial lateral offset sqrt(a^2 + p^2) <= r?
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Bit:
    """Slot and blade dimensions for one screw size, m: slot width n, head diameter dk,
    blade thickness b and blade width W."""

    slot_width: float
    head_diameter: float
    blade_thickness: float
    blade_width: float

    def __post_init__(self) -> None:
        if not 0 < self.blade_thickness <= self.slot_width:
            raise ValueError(f"blade thickness {self.blade_thickness} m must be in (0, slot width {self.slot_width} m]")
        if not 0 < self.blade_width <= self.head_diameter:
            raise ValueError(f"blade width {self.blade_width} m must be in (0, head diameter {self.head_diameter} m]")

    @property
    def perpendicular_bound(self) -> float:
        """Tolerant bound on |p|: the blade overlaps the slot, (n + b) / 2."""
        return 0.5 * (self.slot_width + self.blade_thickness)

    @property
    def strict_bound(self) -> float:
        """Strict bound on |p|: the blade fits between the slot edges, (n - b) / 2."""
        return 0.5 * (self.slot_width - self.blade_thickness)

    @property
    def along_bound(self) -> float:
        """Bound on |a|: the blade lands on the head, (dk - W) / 2 + b."""
        return 0.5 * (self.head_diameter - self.blade_width) + self.blade_thickness


@dataclass(frozen=True)
class LateralOffset:
    """The tip relative to the slot centre: along and across the slot on the head plane, height
    above it (m), and the tool's tilt from the screw axis (rad)."""

    along: float
    perpendicular: float
    height: float
    tilt: float

    @property
    def radial(self) -> float:
        return float(np.hypot(self.along, self.perpendicular))


def lateral_offset(tip: np.ndarray, slot_center: np.ndarray, slot_direction: np.ndarray,
                   screw_axis: np.ndarray, tool_axis: np.ndarray) -> LateralOffset:
    """Decompose the tip's offset (any common frame, m) in the slot's frame.

    slot_direction: a vector along the slot on the head plane; screw_axis: the head's outward
    normal; tool_axis: the bit's axis (either sign). Directions need not be unit length.
    """
    normal = _unit(screw_axis)
    along_dir = _unit(slot_direction - (slot_direction @ normal) * normal)
    across_dir = np.cross(normal, along_dir)
    d = np.asarray(tip, dtype=float) - np.asarray(slot_center, dtype=float)
    tilt = float(np.arccos(np.clip(abs(_unit(tool_axis) @ normal), 0.0, 1.0)))
    return LateralOffset(float(d @ along_dir), float(d @ across_dir), float(d @ normal), tilt)


def engages(offset: LateralOffset, bit: Bit, max_tilt: float, strict: bool = False) -> bool:
    """Whether the spinning blade engages the slot when pushed down (strict: without edge contact)."""
    across = bit.strict_bound if strict else bit.perpendicular_bound
    return (abs(offset.perpendicular) <= across and abs(offset.along) <= bit.along_bound
            and offset.tilt <= max_tilt)


def _unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    norm = float(np.linalg.norm(v))
    if norm == 0:
        raise ValueError("a direction of zero length")
    return v / norm

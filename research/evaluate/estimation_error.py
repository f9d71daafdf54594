"""Estimation error open loop (the test split) against closed loop (every estimate the servo acted on).

Open loop: `eval/predictions.csv`, one row per test-split sample (distance_mm = |label|, error_mm =
|estimate - label|). Closed loop: `eval/trajectories.csv`, one row per 10 Hz estimate of every trial (the
estimate and the simulator's true tip-minus-slot offset at the instant the images were rendered, mm, torso
frame). Both are binned by the true distance; the test split's benchmarks (distance exactly 0: the tip on the
slot, as teleoperation left it) get a bin of their own, since closed loop never sits exactly there.
The closed-loop estimates are also split by where the tip truly was: above the slot's plane (true z >= 0,
torso frame: the upper hemisphere every data point is drawn from, `research.data.distances`) or below it
(beside the screw head, or in the slot), where the network has seen no data; `below_plane` says where such a
tip was: over the head (in it, or in its slot), inside the fixture plate (below the head's foot, the head height
k under the slot centre), or beside the head above the plate (the screw axis taken as torso z).

Near the slot, closed loop: whether the error is a bias toward zero or noise, per finer true-distance bin: the
gain along the truth (median of estimate . true / |true|^2: 1 an unbiased magnitude, 0.3 an estimate a third of
the true offset) and the direction (median cosine between estimate and truth: 1 the right direction).

At convergence: the last estimate of each trial that converged, i.e. what the servo believed when it stopped
(|estimate|, below `control.converge_threshold` by construction) against where the tip really was.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np

from research.sim.world import ISO1207

BIN_EDGES_MM = (0.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0, np.inf)  # true-distance bins, mm
BENCHMARK = "benchmark"  # the bin label of test samples at distance exactly 0
NEAR_EDGES_MM = (0.0, 0.5, 1.0, 1.5, 2.0, 4.0, 8.0)  # the finer bins of the near-the-slot table, mm


@dataclass(frozen=True)
class BinStats:
    """The estimation error of the samples whose true distance lies in [lo, hi) mm (or the benchmarks)."""

    label: str
    lo_mm: float  # the bin's lower edge (-1 for the benchmarks): the order bins are shown in
    n: int
    median_mm: float
    q25_mm: float
    q75_mm: float


def open_loop(rows: Sequence[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(true distance, error) in mm of the test-split prediction rows."""
    return (np.array([float(r["distance_mm"]) for r in rows]), np.array([float(r["error_mm"]) for r in rows]))


def closed_loop(rows: Sequence[dict], side: str = "all") -> tuple[np.ndarray, np.ndarray]:
    """(true distance, error) in mm of the closed-loop estimates: |true| and |estimate - true|; `side` "all",
    "above" (true z >= 0, the data's hemisphere) or "below" (true z < 0) the slot's plane."""
    return _closed_loop(_vectors(rows, "est"), _vectors(rows, "true"), side)


def _closed_loop(est: np.ndarray, true: np.ndarray, side: str) -> tuple[np.ndarray, np.ndarray]:
    keep = {"all": np.ones(len(true), bool), "above": true[:, 2] >= 0, "below": true[:, 2] < 0}[side]
    return np.linalg.norm(true[keep], axis=1), np.linalg.norm(est[keep] - true[keep], axis=1)


def binned(distance_mm: np.ndarray, error_mm: np.ndarray, benchmark_bin: bool) -> list[BinStats]:
    """Median and quartiles of the error per true-distance bin (empty bins left out); with `benchmark_bin`,
    distance exactly 0 is a bin of its own and the first distance bin starts above 0."""
    out = []
    at_zero = distance_mm == 0.0
    if benchmark_bin and at_zero.any():
        out.append(_stats(BENCHMARK, -1.0, error_mm[at_zero]))
    for lo, hi in zip(BIN_EDGES_MM[:-1], BIN_EDGES_MM[1:]):
        inside = (distance_mm >= lo) & (distance_mm < hi)
        if benchmark_bin:
            inside &= ~at_zero
        if inside.any():
            out.append(_stats(_bin_label(lo, hi), lo, error_mm[inside]))
    return out


@dataclass(frozen=True)
class NearBin:
    """Closed-loop estimates whose true distance lies in [lo, hi) mm: how their magnitude and direction compare."""

    label: str
    n: int
    gain_along: float  # median of est . true / |true|^2 (1: unbiased; < 1: shrunk toward zero)
    cosine: float  # median cosine between est and true (1: the right direction)


def near_slot(est: np.ndarray, true: np.ndarray) -> list[NearBin]:
    """Per NEAR_EDGES_MM bin (empty ones left out), the gain along the truth and the direction of the
    estimates `est` of the true offsets `true` ((n, 3), mm)."""
    distance = np.linalg.norm(true, axis=1)
    out = []
    for lo, hi in zip(NEAR_EDGES_MM[:-1], NEAR_EDGES_MM[1:]):
        inside = (distance >= lo) & (distance < hi) & (distance > 0)
        if inside.any():
            dot, d = np.sum(est[inside] * true[inside], axis=1), distance[inside]
            cosine = dot / np.maximum(d * np.linalg.norm(est[inside], axis=1), 1e-12)
            out.append(NearBin(_bin_label(lo, hi), int(inside.sum()), float(np.median(dot / d ** 2)),
                               float(np.median(cosine))))
    return out


def last_estimates(trajectory_rows: Sequence[dict], trial_rows: Sequence[dict]) -> list[dict]:
    """The trajectory row of each converged trial's last estimate: what the servo believed when it stopped."""
    converged = {(r["screw"], r["seed"]) for r in trial_rows if r["reason"] == "converged"}
    last: dict[tuple[str, str], dict] = {}
    for r in trajectory_rows:
        key = (r["screw"], r["seed"])
        if key in converged and (key not in last or float(r["time_s"]) >= float(last[key]["time_s"])):
            last[key] = r
    return list(last.values())


def at_convergence(trajectory_rows: Sequence[dict], trial_rows: Sequence[dict]) -> dict[str, float]:
    """Medians over the converged trials of their last estimate: |estimate|, |true| and |estimate - true|, mm."""
    rows = last_estimates(trajectory_rows, trial_rows)
    if not rows:
        return {"trials": 0}
    est, true = _vectors(rows, "est"), _vectors(rows, "true")
    return {"trials": len(rows), "estimate_mm": float(np.median(np.linalg.norm(est, axis=1))),
            "true_mm": float(np.median(np.linalg.norm(true, axis=1))),
            "error_mm": float(np.median(np.linalg.norm(est - true, axis=1)))}


@dataclass(frozen=True)
class BelowPlane:
    """Where the tip was when below the slot's plane, as shares of all closed-loop estimates, and how many of
    the trials that did not converge ended inside the plate (tip height below -k)."""

    over_head: float  # within the head's radius dk/2 and above its foot: in the head, or in its slot
    in_plate: float  # below the head's foot
    beside_head: float  # outside the head's radius, above the plate
    unconverged: int
    unconverged_in_plate: int


def below_plane(trajectory_rows: Sequence[dict], trial_rows: Sequence[dict]) -> BelowPlane:
    """Where the closed-loop tips below the slot's plane were, and where the unconverged trials ended."""
    true = _vectors(trajectory_rows, "true")
    screws = [int(r["screw"]) for r in trajectory_rows]
    foot = -np.array([ISO1207[s].k for s in screws]) * 1e3  # mm below the slot centre
    radius = np.array([ISO1207[s].dk / 2 for s in screws]) * 1e3
    below, lateral = true[:, 2] < 0, np.linalg.norm(true[:, :2], axis=1)
    in_plate = below & (true[:, 2] < foot)
    share = (lambda mask: float(np.mean(mask))) if len(true) else (lambda mask: 0.0)
    unconverged = [r for r in trial_rows if r["reason"] != "converged"]
    return BelowPlane(share(below & ~in_plate & (lateral < radius)), share(in_plate),
                      share(below & ~in_plate & (lateral >= radius)), len(unconverged),
                      sum(float(r["height_mm"]) < -ISO1207[int(r["screw"])].k * 1e3 for r in unconverged))


@dataclass(frozen=True)
class ModelErrors:
    """One model's binned errors: open loop, closed loop (all, above and below the slot's plane), and the
    convergence medians."""

    open_loop: list[BinStats]
    closed_loop: list[BinStats]
    above: list[BinStats]
    below: list[BinStats]
    below_fraction: float
    where_below: BelowPlane
    final: dict[str, float]
    near: list[NearBin]


def model_errors(predictions: Sequence[dict], trajectories: Sequence[dict], trials: Sequence[dict]) -> ModelErrors:
    """Everything this module measures for one model, from its eval files' rows."""
    est, true = _vectors(trajectories, "est"), _vectors(trajectories, "true")
    closed = {side: binned(*_closed_loop(est, true, side), benchmark_bin=False) for side in ("all", "above", "below")}
    return ModelErrors(binned(*open_loop(predictions), benchmark_bin=True), closed["all"], closed["above"],
                       closed["below"], float(np.mean(true[:, 2] < 0)) if len(true) else 0.0,
                       below_plane(trajectories, trials), at_convergence(trajectories, trials), near_slot(est, true))


def markdown(tables: dict[str, ModelErrors], command: str) -> str:
    """One Markdown table per model (open and closed loop side by side per bin), then the convergence rows."""
    lines = ["# Estimation error: open loop (test split) against closed loop (the servo's estimates)", "",
             f"Made by `{command}` from each point's eval/predictions.csv and eval/trajectories.csv. "
             "Median [quartiles] of |estimate - true| in mm per true-distance bin; n = samples (open loop) or "
             "10 Hz estimates (closed loop). `benchmark`: test samples with the tip exactly on the slot.", ""]
    for model, m in tables.items():
        lines += [f"## {model}", "", "| true distance (mm) | open loop: n | error (mm) | closed loop: n | error (mm) "
                  "| closed, tip above the slot's plane: n | error (mm) | closed, below it: n | error (mm) |",
                  "|---|---|---|---|---|---|---|---|---|"]
        columns = [{b.label: b for b in bins} for bins in (m.open_loop, m.closed_loop, m.above, m.below)]
        for label in ordered_labels([*m.open_loop, *m.closed_loop, *m.above, *m.below]):
            lines.append(f"| {label} | " + " | ".join(_cells(column.get(label)) for column in columns) + " |")
        lines += ["", f"{100 * m.below_fraction:.0f}% of the closed-loop estimates were made with the tip below the "
                  "slot's plane (true z < 0, torso frame), where the default data has no point (data.beside_head puts some there): "
                  f"{100 * m.where_below.over_head:.0f}% over the head (in it or in its slot), "
                  f"{100 * m.where_below.in_plate:.0f}% inside the plate, {100 * m.where_below.beside_head:.0f}% "
                  f"beside the head above the plate. Of the {m.where_below.unconverged} trials that did not converge, "
                  f"{m.where_below.unconverged_in_plate} ended inside the plate."]
        if m.near:
            lines += ["", "Near the slot, closed loop (a bias toward zero, or noise?): the gain along the truth is the "
                      "median of estimate . true / |true|^2 (1: unbiased, < 1: shrunk toward zero), the direction the "
                      "median cosine between estimate and truth.", "",
                      "| true distance (mm) | n | gain along the truth | direction (cosine) |", "|---|---|---|---|",
                      *(f"| {b.label} | {b.n} | {b.gain_along:.2f} | {b.cosine:.2f} |" for b in m.near), ""]
        if m.final.get("trials"):
            lines += [f"At convergence ({m.final['trials']} converged trials, medians): the servo's last estimate "
                      f"{m.final['estimate_mm']:.2f} mm, the true offset {m.final['true_mm']:.2f} mm, their "
                      f"difference {m.final['error_mm']:.2f} mm."]
        lines.append("")
    return "\n".join(lines)


def csv_rows(tables: dict[str, ModelErrors]) -> list[dict]:
    """The binned statistics as flat rows (model, loop, bin, n, median, quartiles)."""
    rows = []
    for model, m in tables.items():
        for loop, bins in (("open", m.open_loop), ("closed", m.closed_loop), ("closed_above_plane", m.above),
                           ("closed_below_plane", m.below)):
            rows += [{"model": model, "loop": loop, "bin_mm": b.label, "n": b.n, "median_mm": round(b.median_mm, 4),
                      "q25_mm": round(b.q25_mm, 4), "q75_mm": round(b.q75_mm, 4)} for b in bins]
    return rows


def _vectors(rows: Sequence[dict], prefix: str) -> np.ndarray:
    return np.array([[float(r[f"{prefix}_{axis}_mm"]) for axis in "xyz"] for r in rows]).reshape(-1, 3)


def _stats(label: str, lo_mm: float, errors: np.ndarray) -> BinStats:
    q25, median, q75 = np.percentile(errors, [25, 50, 75])
    return BinStats(label, lo_mm, int(errors.size), float(median), float(q25), float(q75))


def ordered_labels(bins: Sequence[BinStats]) -> list[str]:
    """The distinct labels of `bins`: benchmarks first, then the distance bins by their lower edge."""
    return [label for _, label in sorted({(b.lo_mm, b.label) for b in bins})]


def _bin_label(lo: float, hi: float) -> str:
    return f"{lo:g}+" if np.isinf(hi) else f"{lo:g}-{hi:g}"


def _cells(b: BinStats | None) -> str:
    return "0 | -" if b is None else f"{b.n} | {b.median_mm:.2f} [{b.q25_mm:.2f}-{b.q75_mm:.2f}]"

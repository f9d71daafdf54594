"""Where a closed loop went: the true tip-to-slot offsets an evaluation recorded at each 10 Hz estimate
(`eval/trajectories.csv`), per screw size: the offsets of a DAgger-like share of a dataset's points
(`data.visited`, `data.visited_fraction`), so that the network sees the states its own servo visits (beside
and over the head, below its top plane) labelled by the same kinematics as every other point."""

from __future__ import annotations

import hashlib
import pathlib
from collections.abc import Sequence

import numpy as np

from research import files
from research._validate import ConfigError

COLUMNS = ("screw", "true_x_mm", "true_y_mm", "true_z_mm")  # of research.evaluate's trajectories.csv


def fingerprint(path: str) -> str:
    """SHA-1 of the file's bytes, decompressed for its `.gz` copy ('' for no file): what a dataset made from it
    depends on, not its path or how it is stored."""
    return hashlib.sha1(files.plain_bytes(_existing(path))).hexdigest() if path else ""


def load(path: str, screws: Sequence[int], max_distance: float) -> dict[int, np.ndarray]:
    """Per screw size of `screws`, the true offsets (N, 3) m (tip minus slot centre, torso frame) of the
    trajectory rows of that size no farther than `max_distance` m. Refuses, naming data.visited, a file
    without the columns or without such a row for one of the sizes."""
    rows = files.read_csv(_existing(path))
    missing = [c for c in COLUMNS if not rows or c not in rows[0]]
    if missing:
        raise ConfigError(f"config key 'data.visited': {path} has no rows with columns {missing} "
                          "(it should be an evaluation's eval/trajectories.csv)")
    offsets = np.array([[float(r[c]) for c in COLUMNS[1:]] for r in rows]) / 1000.0
    screw = np.array([int(r["screw"]) for r in rows])
    near = np.linalg.norm(offsets, axis=1) <= max_distance
    table = {s: offsets[near & (screw == s)] for s in screws}
    empty = [f"M{s}" for s, t in table.items() if not len(t)]
    if empty:
        raise ConfigError(f"config key 'data.visited': {path} has no estimate within data.max_distance = "
                          f"{max_distance} m of an {', '.join(empty)} screw's slot")
    return table


def _existing(path: str) -> pathlib.Path:
    """`path`, or its `.gz` copy where only that exists; refused, naming data.visited, where neither does."""
    file = files.csv_file(path)
    if not file.is_file():
        raise ConfigError(f"config key 'data.visited': no such file {path} (an evaluation's eval/trajectories.csv, "
                          "or its .gz copy)")
    return file

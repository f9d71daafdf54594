"""Sweeps: a config file's `sweep:` points (lists of overrides), each run into its own run directory.

A point named P of a config named N runs as config name `N-P` (so `runs/N-P/`). Finished points are
skipped unless forced; the rows of every point's evaluation summary are collected into one table.
"""

from __future__ import annotations

import csv
import pathlib
from concurrent.futures import ProcessPoolExecutor
from typing import Sequence

from research.config import Config, ConfigError, load_config, read_sweep


def sweep_configs(path: str | pathlib.Path, overrides: Sequence[str] = (),
                  only: Sequence[str] = ()) -> list[tuple[str, Config]]:
    """(point name, validated config) of every point in the file (or just `only`); all checked up front."""
    points = read_sweep(path) or {"main": []}
    unknown = set(only) - set(points)
    if unknown:
        raise ConfigError(f"sweep points {sorted(unknown)} not in {path}; it has {sorted(points)}")
    base = load_config(path, overrides)
    out = []
    for name, point in points.items():
        if only and name not in only:
            continue
        out.append((name, load_config(path, [*point, *overrides, f"name={base.name}-{name}"])))
    return out


def _run(item: tuple[str, Config, bool]) -> tuple[str, dict]:
    from research.env import configure

    configure()
    from research.pipeline import run_point

    name, config, force = item
    return name, run_point(config, force=force)


def run_sweep(path: str | pathlib.Path, overrides: Sequence[str] = (), force: bool = False,
              parallel: int = 1, only: Sequence[str] = ()) -> list[dict]:
    """Run every point (in `parallel` processes); returns one row per point and screw."""
    configs = sweep_configs(path, overrides, only)
    items = [(name, config, force) for name, config in configs]
    if parallel > 1:
        with ProcessPoolExecutor(parallel) as pool:
            results = list(pool.map(_run, items))
    else:
        results = [_run(item) for item in items]
    rows = []
    for name, summary in results:
        for row in summary.get("summary", []):
            rows.append({"point": name, **row})
    return rows


def write_table(rows: list[dict], path: pathlib.Path, preamble: str = "") -> None:
    """Rows as CSV at `path` (.csv) and a Markdown table beside it (.md), after `preamble` (Markdown)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not rows:
        return
    keys = list(rows[0])
    with open(path.with_suffix(".csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, keys)
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(_fmt(r[k]) for k in keys) + " |" for r in rows]
    path.with_suffix(".md").write_text((preamble.rstrip() + "\n\n" if preamble else "") + "\n".join(lines) + "\n")


def _fmt(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)

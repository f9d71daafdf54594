"""Sweeps: a config file's `sweep:` points (lists of overrides), each run into its own run directory.

A point named P of a config named N runs as config name `N-P` (so `runs/N-P/`). Each point runs
dataset -> train -> evaluate (`research.pipeline.run_point`): finished stages are skipped unless forced, an
interrupted dataset or training resumes, and a point whose training equals a finished one's adopts it. So a
sweep that was stopped is finished by running it again. Points run one after the other in this process, or
`parallel` at a time in fresh processes: then the datasets are made first (points share them, and one file
is written by one process), and points that would train the same network wait for the first of them.
A point that fails does not stop the others; the rows of every finished point's evaluation summary are
collected into one table. `collect_sweep` only collects: it adopts finished twins and runs nothing.
"""

from __future__ import annotations

import csv
import multiprocessing
import pathlib
import sys
import traceback
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace
from typing import Sequence

from research.config import Config, ConfigError, load_config, read_sweep, to_yaml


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


def seed_groups(points: Sequence[tuple[str, Config]]) -> dict[str, list[str]]:
    """The points grouped by setting: points whose configs differ only in `seed` (and their names) share a group,
    named after its first point; groups and their points in sweep order. Two seeds of each setting give groups of
    two, which the ablation figures draw as one entry."""
    groups: dict[str, list[str]] = {}
    group_of: dict[str, str] = {}  # a setting (its config without seed and name, as YAML) -> its group's name
    for name, config in points:
        setting = to_yaml(replace(config, seed=0, name="setting"))
        groups.setdefault(group_of.setdefault(setting, name), []).append(name)
    return groups


@dataclass
class SweepResult:
    """What a sweep left: one row per finished point and screw, the points that failed (name: error) and, when
    only collected, the points not yet run and those whose closed loop came back without its eval marker (their
    rows are in `rows`; `research.pipeline.closed_loop_only`)."""
    rows: list[dict] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    missing: list[str] = field(default_factory=list)
    closed_loop_only: list[str] = field(default_factory=list)


def run_sweep(path: str | pathlib.Path, overrides: Sequence[str] = (), force: bool = False,
              parallel: int = 1, only: Sequence[str] = ()) -> SweepResult:
    """Run every point (or `only`), one after the other or `parallel` at a time; see the module's docstring."""
    if parallel < 1:
        raise ValueError(f"parallel={parallel}: must be >= 1")
    points = sweep_configs(path, overrides, only)
    if parallel == 1:
        outcomes = {name: _run_point(config, force) for name, config in points}
    else:
        outcomes = _run_in_processes(points, force, parallel)
    result = SweepResult()
    for name, _ in points:  # in the file's order
        summary, error = outcomes[name]
        if error:
            result.failed[name] = error
        else:
            result.rows += [{"point": name, **row} for row in summary.get("summary", [])]
    return result


def collect_sweep(path: str | pathlib.Path, overrides: Sequence[str] = (), only: Sequence[str] = ()) -> SweepResult:
    """The rows of every point (or `only`) that finished, here or through twins it adopts; runs and makes nothing,
    so points trained elsewhere (a GPU's, collected into the run root) become a table without a CPU training of
    the ones still missing, which it lists."""
    from research.pipeline import adopt_finished, closed_loop_only

    result = SweepResult()
    for name, config in sweep_configs(path, overrides, only):
        summary = adopt_finished(config)
        if summary is None and (summary := closed_loop_only(config)) is not None:
            result.closed_loop_only.append(name)
        if summary is None:
            result.missing.append(name)
        else:
            result.rows += [{"point": name, **row} for row in summary.get("summary", [])]
    return result


def _run_point(config: Config, force: bool, until: str = "eval") -> tuple[dict, str]:
    """(summary, '') of one point run to stage `until`, or ({}, the error) if it failed (its traceback printed)."""
    from research.pipeline import run_point

    try:
        return run_point(config, force=force, until=until), ""
    except Exception as err:  # noqa: BLE001  (one failed point must not stop the others)
        traceback.print_exc()
        print(f"[sweep] {config.name} failed: {type(err).__name__}: {err}", file=sys.stderr, flush=True)
        return {}, f"{type(err).__name__}: {err}"


def _start_process() -> None:
    """A point's process: the environment before jax is imported (no GPU memory taken up front: the points
    share the GPU); it dies with the sweep."""
    from research.env import configure, die_with_parent

    configure()
    die_with_parent()


def waves(points: list[tuple[str, Config]]) -> list[list[tuple[str, Config]]]:
    """The points in rounds that may run at the same time: points that train the same network (same train
    stage key) go into successive rounds, so that each later one adopts the first one's training."""
    from research.pipeline import stage_key

    seen: dict[str, int] = {}
    rounds: list[list[tuple[str, Config]]] = []
    for name, config in points:
        key = stage_key(config, "train")
        index = seen[key] = seen.get(key, -1) + 1
        if index == len(rounds):
            rounds.append([])
        rounds[index].append((name, config))
    return rounds


def _run_in_processes(points: list[tuple[str, Config]], force: bool,
                      parallel: int) -> dict[str, tuple[dict, str]]:
    """Every point's (summary, error), `parallel` processes at a time: first the first point of each dataset
    up to its dataset, then the points round by round (`waves`)."""
    from research.pipeline import dataset_path

    makers: dict[pathlib.Path, Config] = {}
    for _, config in points:
        makers.setdefault(dataset_path(config), config)
    outcomes: dict[str, tuple[dict, str]] = {}
    context = multiprocessing.get_context("spawn")  # never fork a process that may hold jax or GL state
    with ProcessPoolExecutor(parallel, mp_context=context, initializer=_start_process) as pool:
        made = {path: pool.submit(_run_point, config, force, "data") for path, config in makers.items()}
        no_data = {path: error for path, future in made.items() if (error := future.result()[1])}
        for name, config in points:
            if dataset_path(config) in no_data:
                outcomes[name] = ({}, f"no dataset ({dataset_path(config)}): {no_data[dataset_path(config)]}")
        for wave in waves([(name, config) for name, config in points if name not in outcomes]):
            running = {name: pool.submit(_run_point, config, force) for name, config in wave}
            outcomes.update({name: future.result() for name, future in running.items()})
    return outcomes


def write_table(rows: list[dict], path: pathlib.Path, preamble: str = "") -> None:
    """Rows as CSV at `path` (.csv) and a Markdown table beside it (.md), after `preamble` (Markdown). The columns
    are every row's keys in the order they first appear; a row without one leaves its cell empty."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not rows:
        return
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path.with_suffix(".csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, keys, restval="")
        writer.writeheader()
        writer.writerows(rows)
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(_fmt(r.get(k, "")) for k in keys) + " |" for r in rows]
    path.with_suffix(".md").write_text((preamble.rstrip() + "\n\n" if preamble else "") + "\n".join(lines) + "\n")


def _fmt(value) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)

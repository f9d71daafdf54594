"""The evaluation job: closed-loop trials per screw for one estimator, then the table and the GIF.

    evaluate(config, source, out_dir) -> summary dict

`source` is a run directory holding a trained network (used when `eval.estimator == "model"`) or an
estimator factory (a picklable callable of the worker index returning an estimator). With
`eval.estimator == "oracle"` the true offset (plus `eval.oracle_noise`) is used and `source` ignored.

Trials are split round-robin over `eval.workers` processes; each worker builds its estimator once (kept over
several calls in the processes of `trial_workers`) and steps its trials in lockstep batches of `eval.batch`, calling the estimator once per 10 Hz tick on
the stacked observations. Outputs in `out_dir`: trials.csv (one row per trial), trajectories.csv (one row
per 10 Hz estimate: estimated and true offset, and for a network every head's confidence and offset),
summary.csv and table.md (Table II layout), trials.gif, summary.json, config.yaml, provenance.json; with
`eval.record_whole_trials`, recording/trials.csv and trajectories.csv too (every trial run to the time limit). Figures
are drawn from these files by the jobs (`experiments/evaluate.py`, `research.reproduce`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import multiprocessing
import os
import pathlib
import pickle
import shutil
import time

import numpy as np
from concurrent.futures import ProcessPoolExecutor
from typing import Iterator, Sequence

from research import files, locks
from research.config import Config, ConfigError, load_config, to_yaml
from research.control.kinematics import Kinematics
from research.env import configure, die_with_parent
from research.evaluate import stats, stopping
from research.evaluate.conditions import WorldTransform
from research.evaluate.estimators import Estimate, Estimator, EstimatorFactory, head_columns, make_network, make_oracle
from research.evaluate.lockstep import run_lockstep
from research.evaluate.media import record_gif
from research.evaluate.plant import setup_trial, trial_world
from research.evaluate.trial import STOP_FIELDS, TrialSpec, bit_for, judge, trial_specs
from research.evaluate.views import plant_views
from research.provenance import provenance
from research.seeding import stream
from research.sim import cameras, world


def evaluate(config: Config, source: str | pathlib.Path | EstimatorFactory, out_dir: str | pathlib.Path) -> dict:
    """Run every trial, write the outputs into `out_dir` (holding its lock: `research.locks`), return the summary
    (JSON-serialisable)."""
    factory = estimator_factory(config, source)  # checks the run directory before anything is written
    out_dir = pathlib.Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise files.WriteError(f"the evaluation folder {out_dir} is a file: give a directory (--out DIR)")
    with locks.exclusive(out_dir, "evaluate"):
        return _evaluate(config, factory, out_dir)


def _evaluate(config: Config, factory: EstimatorFactory, out_dir: pathlib.Path) -> dict:
    """`evaluate` under its folder's lock."""
    out_dir.mkdir(parents=True, exist_ok=True)
    keep_finished_batches(out_dir, to_yaml(config))
    files.write_text(out_dir / "config.yaml", to_yaml(config))
    files.write_text(out_dir / "provenance.json", json.dumps(provenance(), indent=2))
    label = model_label(config)
    specs = trial_specs(config.eval, list(config.scene.screws))
    start = time.perf_counter()
    partial = out_dir / "partial"  # rows of finished lockstep batches, per worker, until the whole run is done
    if config.eval.record_whole_trials:
        rows, traces = recorded_trials(config, factory, label, specs, out_dir / "recording")
    else:
        rows, traces = run_trials(config, factory, label, specs, partial)
    wall = time.perf_counter() - start
    files.write_text(out_dir / "trajectories.csv", stats.to_csv(traces))
    summary = stats.summarize(rows)
    files.write_text(out_dir / "trials.csv", stats.to_csv(rows))
    files.write_text(out_dir / "summary.csv", stats.to_csv(summary))
    files.write_text(out_dir / "table.md", stats.table_markdown(summary))
    if config.eval.gif_trials:
        per_screw = [[s for s in specs if s.screw == size] for size in config.scene.screws]
        gif_specs = [s for group in zip(*per_screw) for s in group][: config.eval.gif_trials]  # screws take turns
        record_gif(config, factory(0), gif_specs, out_dir / "trials.gif")
    result = {"model": label, "trials": len(rows), "wall_s": wall, "seconds_per_trial": wall / len(rows),
              "workers": config.eval.workers, "summary": summary}
    files.write_text(out_dir / "summary.json", json.dumps(result, indent=2))
    shutil.rmtree(partial, ignore_errors=True)
    return result


def estimator_factory(config: Config, source: str | pathlib.Path | EstimatorFactory) -> EstimatorFactory:
    """The factory each worker calls once: oracle (seeded from the run seed) or the network of `source`, a run
    directory whose best checkpoint must exist and take the images the trials render
    (`CheckpointError`, `ConfigError` otherwise)."""
    if config.eval.estimator == "oracle":
        seed = int(stream(config.seed, "noise", config.eval.seed_offset).integers(2**31))
        return functools.partial(make_oracle, config.eval.oracle_noise, seed)
    if callable(source):
        return source
    from research.train.checkpoints import read_meta  # imports jax and orbax: only when a network is used

    trained = tuple(read_meta(pathlib.Path(source))["image_shape"])
    width, height = cameras.crop_size(config.scene.image_scale)
    if trained != (height, width):
        raise ConfigError(f"config key 'scene.image_scale': {config.scene.image_scale} renders {height}x{width} "
                          f"images, but the network of {source} was trained on {trained[0]}x{trained[1]}: evaluate "
                          f"it at its own scale (scene.image_scale={trained[1] / cameras.CROP[0]:g})")
    fovea = load_config(pathlib.Path(source) / "config.yaml").scene.fovea.size
    if fovea != config.scene.fovea.size:
        raise ConfigError(f"config key 'scene.fovea.size': {config.scene.fovea.size}, but the network of {source} "
                          f"reads fovea windows of {fovea} px (0: none): evaluate it with its own scene.fovea")
    return functools.partial(make_network, str(source))


def keep_finished_batches(out_dir: pathlib.Path, config_text: str) -> None:
    """Keep the finished lockstep batches of an earlier, stopped evaluation into `out_dir` (partial/, and
    recording/partial/) if it ran this very config, so that this one goes on from them; otherwise delete them."""
    folders = [out_dir / "partial", out_dir / "recording" / "partial"]
    finished = [path for folder in folders for path in folder.glob("trials_worker*.csv")]
    if not finished:
        return
    earlier = out_dir / "config.yaml"
    if earlier.exists() and earlier.read_text() == config_text:
        count = sum(len(stats.read_rows([path])) for path in finished)
        print(f"[eval] going on from the {count} trials an earlier run finished ({finished[0].parent})", flush=True)
        return
    print(f"[eval] discarding the finished batches in {out_dir}: they were run with another config", flush=True)
    for folder in folders:
        shutil.rmtree(folder, ignore_errors=True)


def recorded_trials(config: Config, factory: EstimatorFactory, label: str, specs: Sequence[TrialSpec],
                    recording: pathlib.Path) -> tuple[list[dict], list[dict]]:
    """`run_trials` with a stopping rule that never fires (every trial runs to control.time_limit), the whole runs
    written to `recording`/trials.csv and trajectories.csv (while running: `recording`/partial/); returns the rows
    of the configured rule, replayed from them (`research.evaluate.stopping`: equal to running that rule)."""
    never = dataclasses.replace(config, control=dataclasses.replace(config.control, converge_threshold=0.0))
    rows, traces = run_trials(never, factory, label, specs, recording / "partial")
    recording.mkdir(parents=True, exist_ok=True)
    files.write_text(recording / "trials.csv", stats.to_csv(rows))
    files.write_text(recording / "trajectories.csv", stats.to_csv(traces))
    shutil.rmtree(recording / "partial", ignore_errors=True)
    c = config.control
    return stopping.replay(rows, traces, stopping.StopRule(c.converge_threshold, c.converge_ticks, c.converge_on),
                           config.eval)


def model_label(config: Config) -> str:
    """The model column of the rows: the network's registry name, or 'oracle' (with its noise in mm)."""
    if config.eval.estimator == "model":
        return config.model.name
    noise = config.eval.oracle_noise
    return "oracle" if noise == 0 else f"oracle_noise{noise * 1e3:g}mm"


def run_trials(config: Config, factory: EstimatorFactory, label: str, specs: Sequence[TrialSpec],
               partial: pathlib.Path | None = None, transform: WorldTransform | None = None,
               pool: ProcessPoolExecutor | None = None) -> tuple[list[dict], list[dict]]:
    """All trial rows, in `specs` order, and the 10 Hz trajectory rows of every trial (screw, seed, time,
    estimated and true offset in mm, torso frame, then `estimators.head_columns`: the chosen head, every head's
    confidence and offset, empty for the oracle; then `stop_<field>` for `trial.STOP_FIELDS`: the trial row's
    fields had the servo stopped on this estimate's arrival, empty for an estimate still in flight at the end);
    over `eval.workers` processes when more than one. With `partial`, each worker keeps
    `partial/trials_worker<w>.csv` and `trajectories_worker<w>.csv` up to date after every lockstep batch, so that
    a run stopped early leaves the trials it finished (`experiments/eval_table.py` and `stop_rules.py` read them).
    `transform` (an evaluation condition's, `research.evaluate.conditions`) changes every trial's world.
    `pool` (`trial_workers`) runs the shares in processes that outlive this call, keeping their estimators."""
    workers = min(config.eval.workers, len(specs))
    shares = [list(specs[w::workers]) for w in range(workers)]
    arguments = ([config] * workers, [factory] * workers, [label] * workers, shares, range(workers),
                 [partial] * workers, [transform] * workers)
    if pool is not None:
        done = list(pool.map(run_share, *arguments))
    elif workers == 1:
        done = [run_share(config, factory, label, shares[0], 0, partial, transform)]
    else:
        with _worker_processes(workers, _worker_environment) as own:
            done = list(own.map(run_share, *arguments))
    by_spec = {(r["screw"], r["seed"]): r for share, _ in done for r in share}
    return [by_spec[(s.screw, s.seed)] for s in specs], [t for _, share in done for t in share]


@contextlib.contextmanager
def trial_workers(config: Config) -> Iterator[ProcessPoolExecutor | None]:
    """`eval.workers` processes that several `run_trials` calls share (`pool=`), such as the robustness suite's
    levels: each process builds an estimator once per factory and keeps it, so that a level costs its trials
    rather than the workers' start-up (importing jax, loading and compiling the network, about 100 s of a 90-trial
    evaluation on the GPU machine). None for one worker: `run_trials` then runs in this process."""
    if config.eval.workers == 1:
        yield None
        return
    with _worker_processes(config.eval.workers, _kept_estimator_environment) as pool:
        yield pool


def _worker_processes(count: int, initializer) -> ProcessPoolExecutor:
    spawn = multiprocessing.get_context("spawn")  # never fork a process that may hold jax or GL state
    return ProcessPoolExecutor(count, mp_context=spawn, initializer=initializer)


def _worker_environment() -> None:
    """Before a worker imports jax: the usual variables, and no GPU memory preallocation (every worker
    holds its own copy of the network on the one accelerator); it dies with the job."""
    configure()
    die_with_parent()
    os.environ.setdefault("XLA_PYTHON_CLIENT_PREALLOCATE", "false")


_KEPT: dict[bytes, Estimator] | None = None  # in a `trial_workers` process: its estimators, by pickled factory


def _kept_estimator_environment() -> None:
    """`_worker_environment`, in a process that keeps the estimators it builds (`worker_estimator`)."""
    global _KEPT
    _worker_environment()
    _KEPT = {}


def worker_estimator(factory: EstimatorFactory, worker: int) -> Estimator:
    """`factory(worker)`, or in a `trial_workers` process the estimator it built from this factory before. Any
    process may run any share: a factory's estimators answer alike whatever the worker index
    (`estimators.EstimatorFactory`), and none keeps state between calls."""
    if _KEPT is None:
        return factory(worker)
    key = pickle.dumps(factory)
    if key not in _KEPT:
        _KEPT[key] = factory(worker)
    return _KEPT[key]


def run_share(config: Config, factory: EstimatorFactory, label: str, specs: Sequence[TrialSpec],
              worker: int, partial: pathlib.Path | None = None, transform: WorldTransform | None = None
              ) -> tuple[list[dict], list[dict]]:
    """One worker: build the estimator and the world (with `transform`'s objects) once, run `specs` in lockstep
    batches (rows so far to `partial/{trials,trajectories}_worker<worker>.csv` after each, if given). Trials
    already in those files (an earlier run of the same share, stopped) are taken from them, not run again: they
    are the share's first batches, so the rest fall into the same batches as before. Prints where its start-up
    went: the estimator (loading a network), the world and the views, and the first batch (its first estimator and
    render calls compile)."""
    rows, traces = finished_batches(partial, worker) if partial is not None else ([], [])
    done = {(r["screw"], r["seed"]) for r in rows}
    specs = [s for s in specs if (s.screw, s.seed) not in done]
    started = time.perf_counter()
    estimator = worker_estimator(factory, worker)
    ready = time.perf_counter()
    scene = trial_world(config, transform)
    kin = Kinematics(scene.kinematics_xml, world.ARM_JOINTS, world.EE_SITE)
    views = plant_views(config, scene.model, config.eval.batch) if estimator.uses_images and specs else None
    built = time.perf_counter()
    period = 1.0 / config.control.control_hz
    for first in range(0, len(specs), config.eval.batch):
        batch = specs[first:first + config.eval.batch]
        trials = [setup_trial(scene, config, spec, kin, transform) for spec in batch]
        undelivered: list[list[dict]] = [[] for _ in batch]  # each trial's trace rows whose estimate is in flight

        def trace(index: int, tick: int, estimate: Estimate, truth: np.ndarray, batch=batch,
                  undelivered=undelivered) -> None:
            spec = batch[index]
            row = {"model": label, "screw": spec.screw, "seed": spec.seed, "time_s": round(tick * period, 4),
                   **{f"est_{a}_mm": float(v) * 1e3 for a, v in zip("xyz", estimate.offset)},
                   **{f"true_{a}_mm": float(v) * 1e3 for a, v in zip("xyz", truth)},
                   **head_columns(estimate), **{f"stop_{k}": "" for k in STOP_FIELDS}}
            traces.append(row)
            undelivered[index].append(row)

        def delivered(index: int, tick: int, batch=batch, trials=trials, undelivered=undelivered) -> None:
            spec, trial = batch[index], trials[index]
            offset, ce = trial.plant.outcome()
            now = judge(label, spec, offset, ce, trial.start_distance, trial.servo.log, tick * period,
                        bit_for(spec.screw, config.eval), config.eval.max_tilt).row()
            undelivered[index].pop(0).update({f"stop_{k}": now[k] for k in STOP_FIELDS})

        elapsed = run_lockstep([t.plant for t in trials], [t.servo for t in trials], estimator, config.control,
                               on_estimate=trace, views=views, on_delivery=delivered)
        for spec, trial, seconds in zip(batch, trials, elapsed):
            offset, ce = trial.plant.outcome()
            rows.append(judge(label, spec, offset, ce, trial.start_distance, trial.servo.log, seconds,
                              bit_for(spec.screw, config.eval), config.eval.max_tilt).row())
            trial.plant.close()
        if first == 0:
            print(f"[eval] worker {worker}: the estimator after {ready - started:.1f} s, the world and views "
                  f"{built - ready:.1f} s more, the first batch of {len(batch)} trials "
                  f"{time.perf_counter() - built:.1f} s", flush=True)
        if partial is not None:
            partial.mkdir(parents=True, exist_ok=True)
            for name, done in (("trials", rows), ("trajectories", traces)):
                path = partial / f"{name}_worker{worker}.csv"
                files.write_text(path, stats.to_csv(done))  # never a half-written file
    return rows, traces


def finished_batches(partial: pathlib.Path, worker: int | str = "*") -> tuple[list[dict], list[dict]]:
    """The trial and trajectory rows that one worker (or, with "*", every worker) saved after its finished batches
    (`run_share`): screw and seed as ints, success as bools, other values as the CSV text (which writes back
    unchanged); none if there are none."""
    rows = [{**r, "seed": int(r["seed"])}
            for r in stats.read_rows(sorted(partial.glob(f"trials_worker{worker}.csv")))]
    traces = [{**r, "screw": int(r["screw"]), "seed": int(r["seed"])}
              for path in sorted(partial.glob(f"trajectories_worker{worker}.csv")) for r in files.read_csv(path)]
    return rows, traces

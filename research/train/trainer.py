"""The one canonical trainer: `train(config, dataset_path) -> run_dir`.

Per epoch: the training batches of the config's source (`train.source`): 'file', one pass over the dataset
file's shuffled train split (order a pure function of seed and epoch); 'online', `train.online.epoch_groups`
fresh groups from the device executor (`research.data.online`; its position is saved in the checkpoint).
Dropout and augmentation keys are a pure function of seed and step. Then a validation pass on the file's val
split every `train.eval_every` epochs,
one line of metrics appended to `<run_dir>/metrics.jsonl` (keys in `research.train.metrics`, plus
train/samples_seen and train/groups_seen so far), and a
checkpoint (`research.train.checkpoints`) every `train.checkpoint_every` epochs and after the last: the latest
state, and the best parameters so far by validation close-range error (|d| < 16 mm; overall error if no val
sample is that close; the train metric if there is no val split), which are held on the device between
checkpoints. Calling `train` again with the same config and dataset resumes from the latest checkpoint and
gives bit-identical parameters to an uninterrupted run (epochs after that checkpoint are trained again);
with another config or dataset it is refused (`research.runs.claim`). A non-finite loss stops the run
before its epoch is saved.
"""

from __future__ import annotations

import contextlib
import json
import logging
import math
import pathlib
import time
from collections.abc import Iterator

import jax
import jax.numpy as jnp
import numpy as np
from flax import nnx
from tqdm import tqdm

from research import files, locks, runs
from research.config import Config, ConfigError
from research.data.dataset import Dataset, prefetch
from research.data.schema import FOVEA_INPUTS
from research.errors import Refusal
from research.loss import head_spec
from research.model import registry
from research.seeding import jax_key
from research.train import metrics
from research.train.checkpoints import CheckpointError, Checkpoints
from research.train.optimizer import make_optimizer
from research.train.step import Steps, data_mesh


class NonFiniteLoss(Refusal, FloatingPointError):
    """The training loss became NaN or inf."""


class DeviceOutOfMemory(Refusal, MemoryError):
    """The device ran out of memory during training (XLA's RESOURCE_EXHAUSTED)."""


def out_of_memory(error: Exception, config: Config, run_dir: pathlib.Path, epoch: int,
                  saved_epoch: int) -> DeviceOutOfMemory | None:
    """The refusal for an XLA out-of-memory `error` raised in `epoch` (1-based), naming the keys that size what
    the device holds; None for any other error."""
    if not (isinstance(error, jax.errors.JaxRuntimeError) and "RESOURCE_EXHAUSTED" in str(error)):
        return None
    cfg = config.train
    xla = str(error).splitlines()[0][:160]
    buffer = ""
    if cfg.source == "online":
        from research.data.online import online_plan

        buffer = (f", or lower train.online.buffer_groups ({cfg.online.buffer_groups}: the online buffer and the "
                  f"batch in the making take ~{online_plan(config).bytes_needed / 2**30:.1f} GiB)")
    return DeviceOutOfMemory(f"the device ran out of memory in epoch {epoch} of {run_dir} ({xla}): raise "
                             f"train.micro_batches ({cfg.micro_batches}; the step keeps one micro-batch's "
                             f"activations) or lower train.batch_size ({cfg.batch_size}){buffer}; stopped, the last "
                             f"good checkpoint (epoch {saved_epoch}) is kept")


def padded(batch: dict[str, np.ndarray], size: int) -> dict[str, np.ndarray]:
    """The network inputs of `batch` padded to `size` rows, with 'weight' 1 for real rows and 0 for padding."""
    n = len(batch["label"])
    out = {key: batch[key] if n == size else
           np.concatenate([batch[key], np.zeros((size - n, *batch[key].shape[1:]), batch[key].dtype)])
           for key in ("head", "torso", "head_angles", "label", *(k for k in FOVEA_INPUTS if k in batch))}
    out["weight"] = (np.arange(size) < n).astype(np.float32)
    return out


def _evaluate(steps: Steps, params, ds: Dataset, split: str, batch_size: int) -> dict[str, float]:
    total = None
    for batch in ds.batches(split, batch_size, shuffle=False):
        total = metrics.add(total, steps.eval(params, steps.shard_batch(padded(batch, batch_size))))
    return metrics.summarise(total, split)


def _score(epoch_metrics: dict[str, float]) -> float:
    """Model selection score in mm (lower is better): val close-range error, else val error, else (no val
    split) train's."""
    for key in ("val/err_mm_close", "val/err_mm", "train/err_mm_close", "train/err_mm"):
        value = epoch_metrics.get(key, float("nan"))
        if math.isfinite(value):
            return value
    return float("inf")


class DamagedMetrics(Refusal, ValueError):
    """A metrics.jsonl line other than the last is not a metrics record."""


def _keep_metrics_until(path: pathlib.Path, epoch: int, log) -> None:
    """Drop lines of epochs after `epoch` (written after the checkpoint a resumed run starts from), and a last
    line cut short by a killed job (said in `log`); rewritten atomically. A damaged line before the last is
    refused, naming the file and line."""
    if not path.exists():
        return
    lines = path.read_text().splitlines()
    kept = []
    for number, line in enumerate(lines, start=1):
        if not line:
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            if number == len(lines):
                log.info("dropping the last line of %s: it was cut short (%d characters)", path, len(line))
                continue
            raise DamagedMetrics(f"{path}, line {number}: not a metrics record ({line[:60]!r}): the run cannot be "
                                 "resumed; train under another name or delete the directory") from None
        if record["epoch"] <= epoch:
            kept.append(line)
    files.write_text(path, "".join(line + "\n" for line in kept))


@jax.jit
def _all_finite(tree) -> jax.Array:
    """True where every array of `tree` is free of NaN and inf."""
    return jnp.all(jnp.stack([jnp.all(jnp.isfinite(x)) for x in jax.tree.leaves(tree)]))


class FileSource:
    """Training batches from the dataset file's train split: one shuffled pass per epoch (order a pure
    function of seed and epoch), the ragged tail dropped."""

    def __init__(self, ds: Dataset, config: Config, steps: Steps):
        self.ds, self.config, self.steps = ds, config, steps
        self.train_groups = len(np.unique(ds.array("group", "train")))

    def epoch_batches(self, epoch: int) -> Iterator[dict]:
        size = self.config.train.batch_size
        return (self.steps.shard_batch(padded(batch, size))
                for batch in self.ds.batches("train", size, seed=self.config.seed, epoch=epoch))

    def groups_seen(self, epochs: int) -> int:
        """Distinct groups trained on after `epochs` epochs: the whole train split from the first epoch on."""
        return self.train_groups if epochs > 0 else 0

    def position(self, epochs: int) -> dict:
        return {}

    def close(self) -> None:
        """The dataset is closed by the trainer."""


class OnlineTrainSource:
    """Training batches from `research.data.online.OnlineSource`: `train.online.epoch_groups` fresh groups per
    epoch; the generator's position (rounds trained) is saved in the checkpoint's meta."""

    def __init__(self, config: Config, steps: Steps):
        from research.data.online import OnlineSource

        self.online = OnlineSource(config, steps.split)  # its images have scene.image_scale's size, as the
        self.plan = self.online.plan  # validation file's must (runs.claim)

    def epoch_batches(self, epoch: int) -> Iterator[dict]:
        return self.online.epoch_batches(epoch)

    def groups_seen(self, epochs: int) -> int:
        return self.plan.groups_seen(epochs * self.plan.rounds_per_epoch)

    def position(self, epochs: int) -> dict:
        return {"online_round": epochs * self.plan.rounds_per_epoch}

    def close(self) -> None:
        self.online.release()


def steps_per_epoch(config: Config, ds: Dataset) -> int:
    """Train steps of one epoch: the file's train split in whole batches, or the online plan's rounds."""
    if config.train.source == "online":
        from research.data.online import online_plan

        return online_plan(config).steps_per_epoch
    if "train" not in config.data.splits:
        raise ConfigError(f"config key 'data.splits': {list(config.data.splits)} makes a file without training "
                          "groups, and train.source 'file' trains on them: add 'train', or train online")
    steps = len(ds.indices("train")) // config.train.batch_size
    if steps == 0:
        raise ConfigError(f"config key 'train.batch_size': the train split of {ds.path} has "
                          f"{len(ds.indices('train'))} samples, fewer than train.batch_size={config.train.batch_size}")
    return steps


def _train_epoch(steps: Steps, params, opt_state, source: FileSource | OnlineTrainSource, config: Config,
                 epoch: int, step: int, epoch_steps: int, log: logging.Logger | None = None):
    """One epoch of `source`'s batches: (params, opt_state, summed batch metrics, next step). Given `log` (the first
    epoch of this process), it logs where the epoch's start went: the seconds until the first batch was ready, and
    the seconds of the first step's call (tracing and compiling the step, or loading it from the compile cache; the
    step itself then runs asynchronously)."""
    cfg = config.train
    total, start = None, time.time()
    bar = tqdm(total=epoch_steps * cfg.batch_size, unit="sample", unit_scale=True,
               leave=False, desc=f"epoch {epoch + 1}/{cfg.epochs}", disable=jax.process_index() != 0)
    for batch in prefetch(source.epoch_batches(epoch), cfg.prefetch):  # made and sent ahead in a thread
        ready = time.time()
        params, opt_state, sums = steps.train(params, opt_state, batch, np.int32(step))
        if log is not None:
            log.info("start-up: the first batch after %.1f s, the first step's call (tracing and compiling) %.1f s",
                     ready - start, time.time() - ready)
            log = None
        total = metrics.add(total, sums)
        step += 1
        bar.update(cfg.batch_size)
    bar.close()
    return params, opt_state, total, step


def train(config: Config, dataset_path: str | pathlib.Path) -> pathlib.Path:
    """Train `config.model` on the dataset file's train split (`train.source: file`) or on fresh groups from the
    device executor (`online`), validating on the file's val split; return the run directory (created or
    resumed)."""
    if config.train.distributed:
        jax.distributed.initialize()
    held = locks.exclusive(pathlib.Path(config.run_root) / config.name, "train") if jax.process_index() == 0 \
        else contextlib.nullcontext()  # one training per run directory (the first process of several holds it)
    with held:
        return _train(config, dataset_path)


def _train(config: Config, dataset_path: str | pathlib.Path) -> pathlib.Path:
    """`train` under its run directory's lock."""
    cfg = config.train
    ds = Dataset.open(dataset_path)
    mesh = data_mesh()
    if cfg.batch_size % mesh.size:
        raise ConfigError(f"config key 'train.batch_size': {cfg.batch_size} must be a multiple of the {mesh.size} "
                          "devices")
    epoch_steps = steps_per_epoch(config, ds)
    runs.claim(config, ds)  # refuses a run directory of another config or dataset, before anything is written
    run_dir = runs.run_dir(config, "train")
    log = runs.job_logger(run_dir, "train")
    graphdef, params = nnx.split(registry.build(config.model, ds.image_shape, registry.init_rngs(config.seed),
                                                fovea=config.scene.fovea.size > 0))
    tx = make_optimizer(cfg, cfg.epochs * epoch_steps)
    steps = Steps(graphdef, head_spec(config.model), tx, cfg.loss_k, cfg.augment, jax_key(config.seed, "noise"), mesh,
                  cfg.shift_pixels, cfg.benchmark_weight, cfg.micro_batches)
    source = FileSource(ds, config, steps) if cfg.source == "file" else OnlineTrainSource(config, steps)
    params = steps.replicate(params)
    opt_state = steps.replicate(tx.init(params))
    checkpoints = Checkpoints(run_dir)
    meta = {"epoch": 0, "step": 0, "best_score": float("inf"), "image_shape": list(ds.image_shape),
            **source.position(0)}
    restored = checkpoints.restore_latest(params, opt_state)
    if restored is not None:
        params, opt_state, meta = restored
        stored = {k: meta.get(k) for k in source.position(0)}
        if stored != source.position(meta["epoch"]):
            raise runs.RunMismatch(f"the latest checkpoint of {run_dir} (epoch {meta['epoch']}) holds the training "
                                   f"stream at {stored}, but this config puts epoch {meta['epoch']} at "
                                   f"{source.position(meta['epoch'])}: start afresh under another name")
        log.info("resuming %s from epoch %d (step %d)", run_dir, meta["epoch"], meta["step"])
    elif checkpoints.best.latest_step() is not None:  # saved together with a latest one: that one is gone
        raise CheckpointError(f"{run_dir} holds a best checkpoint (epoch {checkpoints.best.latest_step()}) but no "
                              "latest one (checkpoints/latest is missing or empty): it cannot be resumed; train "
                              f"under another name, or delete {run_dir} to start afresh")
    metrics_path = run_dir / "metrics.jsonl"
    if restored is None and metrics_path.exists() and metrics_path.read_text().strip():
        log.info("no checkpoint in %s: training starts from epoch 0 (the lines of epochs never saved are dropped)",
                 run_dir)
    _keep_metrics_until(metrics_path, meta["epoch"], log)
    saved_epoch, best = meta["epoch"], None  # best: (params, meta) better than the saved best, not yet written
    log.info("training %s on %s (validation: %s): %d params, %d devices, %d steps/epoch", config.model.name,
             "fresh groups from the device executor" if cfg.source == "online" else dataset_path, dataset_path,
             sum(x.size for x in jax.tree.leaves(params)), mesh.size, epoch_steps)
    epoch = first_epoch = meta["epoch"]
    try:
        for epoch in range(first_epoch, cfg.epochs):
            start = time.time()
            params, opt_state, total, step = _train_epoch(steps, params, opt_state, source, config, epoch,
                                                          meta["step"], epoch_steps,
                                                          log if epoch == first_epoch else None)
            line = {"epoch": epoch + 1, **metrics.summarise(total, "train"), "train/samples_seen": step * cfg.batch_size,
                    "train/groups_seen": source.groups_seen(epoch + 1)}
            if not (math.isfinite(line["train/loss"]) and bool(_all_finite(params))):
                raise NonFiniteLoss(f"training loss is {line['train/loss']} (or parameters non-finite) in epoch "
                                    f"{epoch + 1} of {run_dir}; stopped, the last good checkpoint "
                                    f"(epoch {saved_epoch}) is kept")
            evaluated = (epoch + 1) % cfg.eval_every == 0 or epoch + 1 == cfg.epochs
            if evaluated:
                validating = time.time()
                line.update(_evaluate(steps, params, ds, "val", cfg.batch_size))
                line["val_seconds"] = time.time() - validating  # the first one compiles the eval step
            line["seconds"] = time.time() - start
            line["samples_per_s"] = epoch_steps * cfg.batch_size / line["seconds"]
            score = _score(line) if evaluated else float("inf")
            is_best = score < meta["best_score"]
            meta = {**meta, "epoch": epoch + 1, "step": step, "best_score": min(score, meta["best_score"]),
                    **source.position(epoch + 1)}
            if jax.process_index() == 0:  # before the checkpoint: a resume drops lines past it
                with metrics_path.open("a") as file:
                    file.write(json.dumps(line) + "\n")
            if is_best:  # a copy: the next step donates `params`
                best = (jax.tree.map(jnp.copy, params), meta)
            if (epoch + 1) % cfg.checkpoint_every == 0 or epoch + 1 == cfg.epochs:
                checkpoints.save(params, opt_state, meta, best)
                saved_epoch, best = epoch + 1, None
            log.info("epoch %d: loss %.4f, err %.2f mm (close %.2f mm), val close %.2f mm, %.0f samples/s",
                     epoch + 1, line["train/loss"], line["train/err_mm"], line["train/err_mm_close"],
                     line.get("val/err_mm_close", float("nan")), line["samples_per_s"])
    except Exception as error:
        refusal = out_of_memory(error, config, run_dir, epoch + 1, saved_epoch)
        if refusal is None:
            raise
        log.error("%s", refusal)
        raise refusal from error
    finally:
        checkpoints.close()
        source.close()
        ds.close()
    return run_dir

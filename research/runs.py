"""Run directories: `runs/<name>/` holding the resolved config, the machine record, logs and metrics.

A run directory that holds a training (checkpoints or metrics) belongs to the config it was trained with
(its `config.yaml`, up to entries that do not change the training: `research.pipeline.stage_key`) and to
one dataset (`dataset.json`: its path and `Dataset.fingerprint`). `claim` refuses to train in it with
anything else; to start afresh, train under another `name` or delete the directory.
"""

from __future__ import annotations

import json
import logging
import pathlib
from typing import Any

from omegaconf import OmegaConf

from research.config import Config, ConfigError, load_config, to_yaml
from research.data.dataset import Dataset, DatasetError
from research.errors import Refusal
from research.pipeline import stage_key
from research.provenance import provenance
from research.sim import cameras


def _training_machine(run_dir: pathlib.Path) -> dict | None:
    """The `machine` record of a run directory's train_provenance.json (research.provenance), None if it has none."""
    path = run_dir / "train_provenance.json"
    return json.loads(path.read_text())["machine"] if path.exists() else None


def _cpus(machine: dict) -> str:
    return f"{machine['cpus']} CPUs ({machine.get('cpu_model', 'model not recorded')})"


def trained_on(run_dir: pathlib.Path) -> str:
    """The machine a run directory's training ran on, in words ('' if it has no provenance)."""
    machine = _training_machine(run_dir)
    return f"{machine['host']}, {_cpus(machine)}, jax on {machine['jax_devices']}" if machine else ""


def trained_card(run_dir: pathlib.Path) -> str:
    """The processor a run directory's training ran on, short: the accelerator (e.g. 'NVIDIA H100 80GB HBM3'), or
    '<n> CPUs (<model>)' where jax ran on the CPU; '' if it has no provenance."""
    machine = _training_machine(run_dir)
    if machine is None:
        return ""
    return _cpus(machine) if machine["jax_devices"] == "cpu" else machine["jax_devices"]


class RunMismatch(Refusal):
    """A run directory holds a training of another config or another dataset."""


DATASET_FILE = "dataset.json"  # in a run directory: the dataset its training is bound to


def holds_training(path: pathlib.Path) -> bool:
    """Whether a run directory holds (part of) a training that a `train` call would resume."""
    return (path / "metrics.jsonl").exists() or (path / "checkpoints").exists()


_AFRESH = "it is not resumed; train under another name (name=...) or delete {path} to start afresh"


def claim(config: Config, dataset: Dataset) -> None:
    """Make `runs/<name>/` ready for training `config` on `dataset`: created, and bound to this dataset
    unless it holds a training of another one. Raises before anything in it is changed: `DatasetError` if
    the dataset's images are not the size `scene.image_scale` gives (the trials render at that size),
    `ConfigError` if its fovea windows are not `scene.fovea`'s,
    `RunMismatch` naming what differs if the directory holds a training of another config (training stage
    key) or dataset (fingerprint)."""
    width, height = cameras.crop_size(config.scene.image_scale)
    if dataset.image_shape != (height, width):
        raise DatasetError(f"{dataset.path} holds {dataset.image_shape[0]}x{dataset.image_shape[1]} images, but "
                           f"scene.image_scale={config.scene.image_scale} gives {height}x{width} (the size the "
                           f"trials render at): train with the scale it was made with (scene.image_scale="
                           f"{dataset.image_shape[1] / cameras.CROP[0]:g}) or generate a dataset at this scale")
    if dataset.fovea_size != config.scene.fovea.size:
        raise ConfigError(f"config key 'scene.fovea.size': {config.scene.fovea.size}, but {dataset.path} has fovea "
                          f"windows of {dataset.fovea_size} px (0: none): train on a dataset made with the same "
                          "scene.fovea")
    path = pathlib.Path(config.run_root) / config.name
    if path.exists() and not path.is_dir():
        raise RunMismatch(f"run directory {path} is a file: train under another name (name=...) or move the file")
    bound = path / DATASET_FILE
    fingerprint = dataset.fingerprint()
    if holds_training(path):
        check_config(path, config)
        if bound.exists():
            old = json.loads(bound.read_text())
            if old["fingerprint"] != fingerprint:
                raise RunMismatch(f"{path} holds a training on another dataset ({old['path']}, fingerprint "
                                  f"{old['fingerprint']}; given {dataset.path}, fingerprint {fingerprint}): "
                                  f"{_AFRESH.format(path=path)}")
    path.mkdir(parents=True, exist_ok=True)
    bound.write_text(json.dumps({"path": str(dataset.path), "fingerprint": fingerprint}, indent=2))


def check_config(path: pathlib.Path, config: Config, remedy: str = _AFRESH) -> None:
    """Refuse `config` for a run directory whose config.yaml has another training stage key, naming the entries
    that differ; `remedy` (formatted with `path`) says what to do instead (default: train afresh)."""
    differ = training_differences(path, config, remedy)
    if differ:
        more = f" and {len(differ) - 5} more" if len(differ) > 5 else ""
        raise RunMismatch(f"{path} holds a training of another config ({', '.join(differ[:5])}{more}): "
                          f"{remedy.format(path=path)}")


def training_differences(path: pathlib.Path, config: Config, remedy: str = _AFRESH) -> list[str]:
    """'key run's value -> config's value' for the entries by which the training in run directory `path` (its
    config.yaml) differs from `config`'s training stage; empty when the stage keys agree. An unreadable config.yaml
    is refused (RunMismatch, with `remedy`)."""
    try:
        old = load_config(path / "config.yaml")
    except ConfigError as err:
        raise RunMismatch(f"{path} holds a training whose config.yaml cannot be read ({err}): "
                          f"{remedy.format(path=path)}") from None
    if stage_key(old, "train") == stage_key(config, "train"):
        return []
    return _training_differences(old, config)


def _training_differences(old: Config, new: Config) -> list[str]:
    """'key old -> new' for each entry whose change alone changes the training stage key (every differing
    entry if none does alone)."""
    old_tree, new_tree = (OmegaConf.to_container(OmegaConf.structured(c)) for c in (old, new))
    old_entries, new_entries = _flat(old_tree), _flat(new_tree)
    differ = [k for k in old_entries if old_entries[k] != new_entries.get(k)]
    key = stage_key(old, "train")

    def matters(entry: str) -> bool:
        tree = OmegaConf.create(old_tree)
        OmegaConf.update(tree, entry, new_entries[entry], merge=False)
        try:
            changed = OmegaConf.to_object(OmegaConf.merge(OmegaConf.structured(Config), tree))
            return stage_key(changed, "train") != key
        except Exception:  # the entry alone makes no valid config (e.g. points_min > points_max): name it
            return True

    named = [k for k in differ if matters(k)] or differ
    return [f"{k} {old_entries[k]} -> {new_entries[k]}" for k in named]


def _flat(tree: dict, prefix: str = "") -> dict[str, Any]:
    """A nested config tree as {dotted key: value}."""
    out = {}
    for k, v in tree.items():
        out.update(_flat(v, f"{prefix}{k}.") if isinstance(v, dict) else {f"{prefix}{k}": v})
    return out


def run_dir(config: Config, job: str) -> pathlib.Path:
    """Create `runs/<name>/` and write `config.yaml` and `<job>_provenance.json` into it."""
    path = pathlib.Path(config.run_root) / config.name
    path.mkdir(parents=True, exist_ok=True)
    (path / "config.yaml").write_text(to_yaml(config))
    (path / f"{job}_provenance.json").write_text(json.dumps(provenance(), indent=2))
    return path


def job_logger(path: pathlib.Path, job: str) -> logging.Logger:
    """A logger writing to `<path>/<job>.log` and to stderr."""
    logger = logging.getLogger(f"research.{job}.{path}")
    if not logger.handlers:
        logger.setLevel(logging.INFO)
        fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s")
        for handler in (logging.FileHandler(path / f"{job}.log"), logging.StreamHandler()):
            handler.setFormatter(fmt)
            logger.addHandler(handler)
        logger.propagate = False
    return logger

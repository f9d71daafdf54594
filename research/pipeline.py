"""One experiment point end to end: dataset (cached by content) -> train -> evaluate.

Each stage writes a marker file when it completes, so re-running a finished point is a no-op unless
`force` is given. Datasets are shared between points whose scene, data and seed agree.
"""

from __future__ import annotations

import hashlib
import json
import pathlib

from omegaconf import OmegaConf

from research.config import Config

DONE = {"train": "train_done.json", "eval": "eval_done.json"}


def dataset_key(config: Config) -> str:
    """A short hash of everything that determines a dataset's contents (scene, data, seed)."""
    fields = {"scene": config.scene, "data": {**vars(config.data), "path": ""}, "seed": config.seed}
    text = OmegaConf.to_yaml(OmegaConf.create(OmegaConf.to_container(OmegaConf.structured(fields))))
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def dataset_path(config: Config) -> pathlib.Path:
    """The configured dataset file, or `<run_root>/datasets/<content hash>.h5`."""
    if config.data.path:
        return pathlib.Path(config.data.path)
    return pathlib.Path(config.run_root) / "datasets" / f"{dataset_key(config)}.h5"


def point_dir(config: Config) -> pathlib.Path:
    return pathlib.Path(config.run_root) / config.name


def ensure_dataset(config: Config, force: bool = False) -> pathlib.Path:
    """Generate the point's dataset unless a complete one exists (an unfinished one is resumed)."""
    from research.data.generate import generate

    path = dataset_path(config)
    if path.exists() and not force:
        return path
    return generate(config, path, resume=not force)


def stage_done(config: Config, stage: str) -> dict | None:
    """The summary a finished stage left behind, or None."""
    marker = point_dir(config) / DONE[stage]
    return json.loads(marker.read_text()) if marker.exists() else None


def mark_done(config: Config, stage: str, summary: dict) -> None:
    path = point_dir(config)
    path.mkdir(parents=True, exist_ok=True)
    (path / DONE[stage]).write_text(json.dumps(summary, indent=2, default=float))


def run_point(config: Config, force: bool = False) -> dict:
    """Dataset, training and evaluation of one config; returns the evaluation summary."""
    from research.evaluate.runner import evaluate
    from research.train.trainer import train

    if not force and stage_done(config, "train") and (summary := stage_done(config, "eval")):
        return summary  # finished (possibly on another machine): the dataset is not needed again
    data = ensure_dataset(config)
    if force or stage_done(config, "train") is None:
        run = train(config, data)
        mark_done(config, "train", {"run_dir": str(run), "dataset": str(data)})
    if force or (summary := stage_done(config, "eval")) is None:
        out = point_dir(config) / "eval"
        summary = evaluate(config, point_dir(config), out)
        summary["offline"] = offline_errors(config, data, out / "predictions.csv")
        mark_done(config, "eval", summary)
    return summary


def offline_errors(config: Config, data: pathlib.Path, path: pathlib.Path) -> dict:
    """Open-loop errors of the point's network on the test split; per-sample rows written to `path`."""
    from research.data.dataset import Dataset
    from research.evaluate.offline import predict_split, write_predictions
    from research.train.predictor import Predictor

    dataset = Dataset.open(data)
    try:
        return write_predictions(predict_split(Predictor.load(point_dir(config)), dataset, "test"),
                                 config.model.name, path)
    finally:
        dataset.close()

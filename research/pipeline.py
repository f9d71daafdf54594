"""One experiment point end to end: dataset (cached by content) -> train -> evaluate.

Each stage writes a marker file when it completes, so re-running a finished point is a no-op unless
`force` is given. Datasets are shared between points whose scene, data and seed agree.
"""

from __future__ import annotations

import hashlib
import json
import pathlib
import shutil

from omegaconf import OmegaConf

from research.config import Config

DONE = {"train": "train_done.json", "eval": "eval_done.json"}
RESULT_NEUTRAL_TRAIN_KEYS = ("checkpoint_every",)  # change how often state is written, not the parameters


def _key(fields: dict) -> str:
    text = OmegaConf.to_yaml(OmegaConf.create(OmegaConf.to_container(OmegaConf.structured(fields))))
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def dataset_key(config: Config) -> str:
    """A short hash of everything that determines a dataset's contents (scene, data, seed)."""
    return _key({"scene": config.scene, "data": {**vars(config.data), "path": ""}, "seed": config.seed})


def stage_key(config: Config, stage: str) -> str:
    """A short hash of every config section a stage's result depends on."""
    train = {k: v for k, v in vars(config.train).items() if k not in RESULT_NEUTRAL_TRAIN_KEYS}
    fields = {"data": dataset_key(config), "model": config.model, "train": train}
    if stage == "eval":
        fields.update(control=config.control, eval=config.eval)
    return _key(fields)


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
    """The summary a finished stage left behind, or None if it has not run with this very config."""
    marker = point_dir(config) / DONE[stage]
    if not marker.exists():
        return None
    summary = json.loads(marker.read_text())
    if summary.get("config_key") != stage_key(config, stage):
        print(f"[pipeline] {marker} was made with another config: {stage} runs again", flush=True)
        return None
    return summary


def mark_done(config: Config, stage: str, summary: dict) -> None:
    path = point_dir(config)
    path.mkdir(parents=True, exist_ok=True)
    summary = {**summary, "config_key": stage_key(config, stage)}
    (path / DONE[stage]).write_text(json.dumps(summary, indent=2, default=float))


STAGES = ("data", "train", "eval")


def run_point(config: Config, force: bool = False, until: str = "eval") -> dict:
    """Dataset, training and evaluation of one config (stopping after stage `until`); returns the evaluation
    summary (the training's or the dataset's when stopped earlier)."""
    from research.evaluate.runner import evaluate
    from research.train.trainer import train

    if until not in STAGES:
        raise ValueError(f"until={until!r}: must be one of {STAGES}")
    trained = None if force else stage_done(config, "train")
    summary = None if force else stage_done(config, "eval")
    if trained and (summary or until == "train"):
        return summary or trained  # finished (possibly on another machine): the dataset is not needed again
    data = ensure_dataset(config)
    if until == "data":
        return {"dataset": str(data)}
    if not trained:
        _clear_stale_training(config, force)
        run = train(config, data)
        trained = {"run_dir": str(run), "dataset": str(data)}
        mark_done(config, "train", trained)
        summary = None  # a new network is evaluated anew
    if until == "train":
        return trained
    if not summary:
        out = point_dir(config) / "eval"
        summary = evaluate(config, point_dir(config), out)
        summary["offline"] = offline_errors(config, data, out / "predictions.csv")
        mark_done(config, "eval", summary)
        summary = stage_done(config, "eval")
    return summary


def _clear_stale_training(config: Config, force: bool) -> None:
    """Remove checkpoints and metrics of a finished training made with another config (or when forced),
    so that the trainer starts afresh instead of resuming them; an unfinished run is left to resume."""
    root = point_dir(config)
    if force or (root / DONE["train"]).exists():
        shutil.rmtree(root / "checkpoints", ignore_errors=True)
        for name in ("metrics.jsonl", DONE["train"], DONE["eval"]):
            (root / name).unlink(missing_ok=True)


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

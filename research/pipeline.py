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

from research import files
from research.config import Config, to_yaml
from research.data import visited
from research.data.config import ALL_SPLITS, SPEED_ONLY
from research.sim.config import LightingConfig

DONE = {"train": "train_done.json", "eval": "eval_done.json"}
# Config entries that change how fast or how often things are done, not what a stage produces.
NOT_HASHED = {"data": SPEED_ONLY, "train": ("checkpoint_every",)}
# Part of every key: raised when the code changes what a stage makes from the same config (every dataset and
# stage key then changes once, and cached results are made anew).
KEY_VERSION = 2


def _key(fields: dict) -> str:
    fields = {"key_version": KEY_VERSION, **fields}
    text = OmegaConf.to_yaml(OmegaConf.create(OmegaConf.to_container(OmegaConf.structured(fields))))
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def _hashed(config: Config, section: str) -> dict:
    """The entries of one config section that determine a stage's result (all but `NOT_HASHED`, `train.online`
    unless the training is online, `train.micro_batches` while 1, `scene.fovea` unless it has a size,
    `scene.lighting` unless it differs from the default ranges, and `data.splits` while it names them all)."""
    skip = (*NOT_HASHED.get(section, ()), *(("online",) if section == "train" and config.train.source == "file" else ()),
            *(("micro_batches",) if section == "train" and config.train.micro_batches == 1 else ()),
            *(("fovea",) if section == "scene" and config.scene.fovea.size == 0 else ()),
            *(("lighting",) if section == "scene" and config.scene.lighting == LightingConfig() else ()),
            *(("splits",) if section == "data" and tuple(config.data.splits) == ALL_SPLITS else ()))
    return {k: v for k, v in vars(getattr(config, section)).items() if k not in skip}


def dataset_key(config: Config) -> str:
    """A short hash of everything that determines a dataset's contents (scene, data, seed; of `data.visited`
    its file's contents, not its path)."""
    data = {**_hashed(config, "data"), "path": "", "visited": visited.fingerprint(config.data.visited)}
    return _key({"scene": _hashed(config, "scene"), "data": data, "seed": config.seed})


def stage_key(config: Config, stage: str) -> str:
    """A short hash of every config section a stage's result depends on."""
    fields = {"data": dataset_key(config), "model": _hashed(config, "model"), "train": _hashed(config, "train")}
    if stage == "eval":
        fields.update(control=config.control, eval=_hashed(config, "eval"))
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
    return generate(config.scene, config.data, config.seed, path, resume=not force)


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


def closed_loop_only(config: Config) -> dict | None:
    """The closed loop's summary (eval/summary.json) of a point whose trials all ran but whose eval marker is
    missing: a GPU call packed it in between, and its open-loop test error never came back. None otherwise (no
    summary, fewer trials than the config's, or a marker, which `stage_done` reads)."""
    if (point_dir(config) / DONE["eval"]).exists():
        return None
    path = point_dir(config) / "eval" / "summary.json"
    summary = json.loads(path.read_text()) if path.is_file() else {}
    return summary if summary.get("trials") == config.eval.trials * len(config.scene.screws) else None


def mark_done(config: Config, stage: str, summary: dict) -> None:
    path = point_dir(config)
    path.mkdir(parents=True, exist_ok=True)
    summary = {**summary, "config_key": stage_key(config, stage)}
    files.write_text(path / DONE[stage], json.dumps(summary, indent=2, default=float))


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
    if until == "data":
        return {"dataset": str(ensure_dataset(config))}
    if not trained:  # a finished twin is adopted, here and below, without the dataset (made only to run a stage)
        _clear_stale_training(config, force)
        twin = None if force else finished_twin(config, "train")
        if twin:
            trained = adopt(config, "train", twin)
        else:
            data = ensure_dataset(config)
            run = train(config, data)
            trained = {"run_dir": str(run), "dataset": str(data)}
            mark_done(config, "train", trained)
        summary = None  # a new network is evaluated anew
    if until == "train":
        return trained
    twin = None if force else finished_twin(config, "eval")
    if twin:
        return adopt(config, "eval", twin)
    if not summary:
        data = ensure_dataset(config)
        out = point_dir(config) / "eval"
        offline = offline_errors(config, data, out / "predictions.csv")  # first: the marker follows the trials at once
        summary = evaluate(config, point_dir(config), out)
        mark_done(config, "eval", {**summary, "offline": offline})
        summary = stage_done(config, "eval")
    return summary


def adopt_finished(config: Config) -> dict | None:
    """The evaluation summary of a point that finished here, or that finishes by adopting twins' training and
    evaluation as `run_point` would; None where a stage would have to run (nothing is run or made)."""
    trained, summary = stage_done(config, "train"), stage_done(config, "eval")
    if trained and summary:
        return summary
    train_twin = None if trained else finished_twin(config, "train")
    eval_twin = finished_twin(config, "eval")
    if not eval_twin or not (trained or train_twin):
        return None
    if train_twin:
        adopt(config, "train", train_twin)
    return adopt(config, "eval", eval_twin)


def finished_twin(config: Config, stage: str) -> pathlib.Path | None:
    """Another point under the same run root that finished `stage` with this very config (same stage key):
    ablation sweeps repeat their base point under several names, and it need not be trained twice."""
    key = stage_key(config, stage)
    for marker in sorted(pathlib.Path(config.run_root).glob(f"*/{DONE[stage]}")):
        if marker.parent.resolve() != point_dir(config).resolve() and \
                json.loads(marker.read_text()).get("config_key") == key:
            return marker.parent
    return None


TWIN_FILES = {"train": ("checkpoints", "metrics.jsonl", "train.log", "train_provenance.json", "dataset.json"),
              "eval": ("eval",)}  # dataset.json: research.runs.DATASET_FILE, the dataset the training is bound to


def adopt(config: Config, stage: str, twin: pathlib.Path) -> dict:
    """Copy a twin point's finished `stage` into this point and mark it done here; returns its summary."""
    root = point_dir(config)
    root.mkdir(parents=True, exist_ok=True)
    files.write_text(root / "config.yaml", to_yaml(config))
    for name in TWIN_FILES[stage]:
        source, target = twin / name, root / name
        if source.is_dir():
            shutil.rmtree(target, ignore_errors=True)
            shutil.copytree(source, target)
        elif source.exists():
            shutil.copyfile(source, target)
    summary = {k: v for k, v in json.loads((twin / DONE[stage]).read_text()).items() if k != "config_key"}
    summary = {**summary, "run_dir": str(root), "adopted_from": str(twin)} if stage == "train" else \
        {**summary, "adopted_from": str(twin)}
    mark_done(config, stage, summary)
    print(f"[pipeline] {config.name}: {stage} adopted from {twin} (same config)", flush=True)
    return stage_done(config, stage)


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

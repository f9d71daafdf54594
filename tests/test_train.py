"""The trainer: a tiny model overfits 32 samples; resume after an interrupt is bit-exact; a run directory
refuses another config or dataset; a 4-device data-parallel step equals a 1-device step; a non-finite loss
stops the run; a damaged checkpoint is named; the predictor loads a run."""

import contextlib
import json
import os
import pathlib
import pickle
import shutil
import subprocess
import sys
import textwrap

import jax
import numpy as np
import pytest
from flax import nnx

from research.config import ConfigError, load_config
from research.data.dataset import Dataset, DatasetError
from research.evaluate.runner import evaluate
from research.files import WriteError
from research.loss import head_spec
from research.model import registry
from research.model.config import TINY
from research.runs import RunMismatch
from research.seeding import jax_key
from research.train import metrics, step as step_module
from research.train.checkpoints import CheckpointError, Checkpoints, restore_params
from research.train.optimizer import learning_rate, make_optimizer
from research.train.predictor import Predictor
from research.train.step import Steps, data_mesh
from research.train import trainer as trainer_module
from research.train.trainer import NonFiniteLoss, padded, train
from synthetic import write_synthetic

H, W = 24, 32
SMALL = [*TINY, "scene.image_scale=0.05", "model.stage_sizes=[1]", "model.enc_layers=0", "train.batch_size=8",
         "train.lr=3e-3", "train.augment=false"]  # image_scale 0.05: the 24x32 images of the synthetic data


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    """6 groups of 8 points: 32 train, 8 val, 8 test samples of 24x32 images."""
    return write_synthetic(tmp_path_factory.mktemp("data") / "tiny.h5", groups=6, points=8, height=H, width=W, seed=0)


@pytest.fixture(scope="module")
def finished(dataset, tmp_path_factory):
    """A run 'r' trained 1 epoch on `dataset`; tests that change it work on a copy (`copy_of`)."""
    return train(config(tmp_path_factory.mktemp("finished"), "r", "train.epochs=1"), dataset)


@pytest.fixture(scope="module")
def interrupted(dataset, tmp_path_factory):
    """A run 'r' of 2 epochs killed just before its epoch-2 checkpoint (`killed_before_checkpoint`); tests work
    on a copy (`copy_of`)."""
    root = tmp_path_factory.mktemp("interrupted")
    with killed_before_checkpoint(2):
        train(config(root, "r", "train.epochs=2"), dataset)
    return root / "r"


def copy_of(run, tmp_path):
    shutil.copytree(run, tmp_path / run.name)
    return tmp_path / run.name


def config(tmp_path, name, *overrides):
    return load_config(None, [*SMALL, f"name={name}", f"run_root={tmp_path}", *overrides])


class Killed(Exception):
    """Stands for the training process being killed."""


@contextlib.contextmanager
def killed_before_checkpoint(epoch):
    """The train() call inside is killed just before it saves the checkpoint of `epoch` (that epoch's metrics
    line is written by then, as in a run killed between the two)."""
    real = Checkpoints.save

    def save(self, params, opt_state, meta, best=None):
        if meta["epoch"] == epoch:
            raise Killed
        real(self, params, opt_state, meta, best)

    with pytest.MonkeyPatch.context() as patch, pytest.raises(Killed):
        patch.setattr(Checkpoints, "save", save)
        yield


def files(run) -> dict:
    """Every file of a run directory and its bytes."""
    return {str(p.relative_to(run)): p.read_bytes() for p in sorted(run.rglob("*")) if p.is_file()}


def make_steps(cfg, mesh, tx=None):
    graphdef, params = nnx.split(registry.build(cfg.model, (H, W), registry.init_rngs(cfg.seed)))
    tx = make_optimizer(cfg.train, 1000) if tx is None else tx
    steps = Steps(graphdef, head_spec(cfg.model), tx, cfg.train.loss_k, cfg.train.augment, jax_key(0, "noise"), mesh)
    return steps, params, tx


def test_learning_rate_schedule():
    cfg = load_config(None, ["train.lr=1e-3", "train.warmup_steps=10", "train.schedule=cosine"]).train
    lr = learning_rate(cfg, 110)
    assert float(lr(0)) == 0 and np.isclose(float(lr(10)), 1e-3) and float(lr(110)) < 1e-9
    assert float(learning_rate(load_config().train, 100)(50)) == 1e-5  # the paper's constant 1e-5


def test_learning_rate_scales_with_the_batch():
    """sqrt: 4x the base batch doubles the peak; linear: 8x multiplies it by 8; none leaves it; the warm-up ends
    at the scaled peak; a scaled peak outside (0, 1) is refused naming the key."""
    def peak(*overrides):
        cfg = load_config(None, ["train.lr=1e-4", "train.warmup_steps=10", "train.lr_base_batch=32", *overrides]).train
        return float(learning_rate(cfg, 100)(10))
    assert np.isclose(peak("train.batch_size=32", "train.lr_scaling=sqrt"), 1e-4)
    assert np.isclose(peak("train.batch_size=128", "train.lr_scaling=sqrt"), 2e-4)
    assert np.isclose(peak("train.batch_size=256", "train.lr_scaling=linear"), 8e-4)
    assert np.isclose(peak("train.batch_size=256"), 1e-4)
    with pytest.raises(ConfigError, match="train.lr"):
        load_config(None, ["train.lr=0.5", "train.batch_size=256", "train.lr_scaling=linear"])
    with pytest.raises(ConfigError, match="train.lr_scaling"):
        load_config(None, ["train.lr_scaling=cubic"])


def test_epoch_metrics_by_hand():
    """Two heads (mu 5 and 20 mm), three samples and a padding row; every summary value checked by hand."""
    spec = head_spec(load_config(None, ["model.name=det_mph", "model.head_mu=[0.005,0.02]",
                                        "model.head_sigma=[0.005,0.01]", "model.head_alpha=[1.6,1.0]"]).model)
    label = np.array([[0.003, 0, 0], [0, 0.012, 0], [0.040, 0, 0], [0.001, 0, 0]], np.float32)  # 3, 12, 40 mm
    offset = np.zeros((4, 2, 3), np.float32)
    offset[0, 0] = [0.002 * 200, 0, 0]   # head 1 (gain 200 1/m) says 2 mm: 1 mm off
    offset[1, 1] = [0, 0.015 * 50, 0]    # head 2 (gain 50 1/m) says 15 mm: 3 mm off
    offset[2, 1] = [0.030 * 50, 0, 0]    # head 2 says 30 mm: 10 mm off
    logits = np.array([[5, 0], [0, 5], [0, 5], [5, 0]], np.float32)
    terms = {"ce": np.zeros(4, np.float32), "dist": np.zeros(4, np.float32)}
    sums = metrics.batch_sums({"offset": offset, "logits": logits}, terms, label,
                              np.array([1, 1, 1, 0], np.float32), spec, k=1.0)
    out = metrics.summarise(sums, "val")
    assert out["val/samples"] == 3 and np.isclose(out["val/err_mm"], (1 + 3 + 10) / 3, atol=1e-4)
    assert np.isclose(out["val/err_mm_close"], (1 + 3) / 2, atol=1e-4)     # |d| < 16 mm: the first two
    assert np.isclose(out["val/zero_err_mm_close"], (3 + 12) / 2, atol=1e-4)  # predicting zero: mean |d|
    assert np.isnan(out["val/err_mm_near"])  # 0 < |d| < 2 mm: only the 1 mm padding row, which does not count
    assert np.isclose(out["val/err_mm_head1"], 1, atol=1e-4) and np.isclose(out["val/err_mm_head2"], 6.5, atol=1e-4)
    assert out["val/conf_acc"] == 1.0


def test_tiny_model_overfits_32_samples(dataset, tmp_path):
    cfg = config(tmp_path, "overfit")
    steps, params, tx = make_steps(cfg, data_mesh())
    batch = steps.shard_batch(padded(next(Dataset.open(dataset).batches("train", 32, shuffle=False)), 32))
    params, opt_state = steps.replicate(params), steps.replicate(tx.init(params))
    before = metrics.summarise(steps.eval(params, batch), "train")["train/err_mm"]
    for i in range(150):
        params, opt_state, _ = steps.train(params, opt_state, batch, np.int32(i))
    after = metrics.summarise(steps.eval(params, batch), "train")["train/err_mm"]
    print(f"overfit 32 samples: mean error {before:.2f} mm -> {after:.2f} mm after 150 steps")
    assert after < before / 10


def test_resume_after_interrupt_is_bit_exact(dataset, tmp_path):
    noisy = ["train.augment=true", "train.shift_pixels=2", "model.dropout=0.2"]  # their keys must resume too
    whole = train(config(tmp_path, "whole", "train.epochs=3", *noisy), dataset)
    with killed_before_checkpoint(2):  # epoch 2 logged, its checkpoint not written
        train(config(tmp_path, "parts", "train.epochs=3", *noisy), dataset)
    assert len((tmp_path / "parts" / "metrics.jsonl").read_text().splitlines()) == 2
    resumed = train(config(tmp_path, "parts", "train.epochs=3", *noisy), dataset)
    _, shapes = nnx.split(nnx.eval_shape(lambda: registry.build(config(tmp_path, "x").model, (H, W),
                                                                registry.init_rngs(0))))
    a, meta_a = restore_params(whole, shapes, "latest")
    b, meta_b = restore_params(resumed, shapes, "latest")
    assert meta_a["epoch"] == meta_b["epoch"] == 3 and meta_a["step"] == meta_b["step"] == 12
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)):
        assert np.array_equal(np.asarray(x), np.asarray(y))
    lines = [json.loads(line) for line in (resumed / "metrics.jsonl").read_text().splitlines()]
    assert [line["epoch"] for line in lines] == [1, 2, 3]
    whole_lines = [json.loads(line) for line in (whole / "metrics.jsonl").read_text().splitlines()]
    assert lines[2]["train/loss"] == whole_lines[2]["train/loss"]
    for key in ("train/loss", "train/dist_loss", "train/conf_acc", "train/err_mm", "train/err_mm_head1",
                "train/err_mm_close", "val/loss", "val/err_mm", "val/err_mm_close", "val/zero_err_mm_close",
                "val_seconds"):
        assert key in lines[-1]
    assert (whole / "checkpoints" / "best").is_dir()
    for run, starts in ((whole, 1), (resumed, 2)):  # each call's first epoch logs where its start went
        assert (run / "train.log").read_text().count("start-up: the first batch after") == starts


def test_a_finished_run_refuses_another_dataset_and_keeps_its_files(dataset, finished, tmp_path):
    """A run directory is bound to its dataset: the same config and name on a regenerated dataset of other
    content (another seed here) is refused, naming both files, and nothing of the old run changes."""
    run = copy_of(finished, tmp_path)
    before = files(run)
    other = write_synthetic(tmp_path / "other.h5", groups=6, points=8, height=H, width=W, seed=1)
    with pytest.raises(RunMismatch, match=f"another dataset \\({dataset}.*given {other}.*delete {run}"):
        train(config(tmp_path, "r", "train.epochs=1"), other)
    assert files(run) == before


def test_an_unfinished_run_refuses_another_config_and_keeps_its_files(dataset, interrupted, tmp_path):
    """A killed run resumed with another learning rate, or with another image size (and its dataset), is
    refused naming the entries that differ, before config.yaml, the provenance or a checkpoint change."""
    run = copy_of(interrupted, tmp_path)
    before = files(run)
    with pytest.raises(RunMismatch, match="another config \\(train.lr 0.003 -> 0.001\\).*name=.*delete"):
        train(config(tmp_path, "r", "train.epochs=2", "train.lr=1e-3"), dataset)
    bigger = write_synthetic(tmp_path / "bigger.h5", groups=6, points=8, height=60, width=80, seed=0)
    with pytest.raises(RunMismatch, match="scene.image_scale 0.05 -> 0.125"):
        train(config(tmp_path, "r", "train.epochs=2", "scene.image_scale=0.125"), bigger)
    with pytest.raises(RunMismatch, match="train.epochs 2 -> 5"):  # more epochs: another schedule, another run
        train(config(tmp_path, "r", "train.epochs=5"), dataset)
    assert files(run) == before


def test_a_run_resumes_from_a_copy_of_its_dataset_and_with_entries_that_change_no_result(dataset, interrupted,
                                                                                         tmp_path):
    copy_of(interrupted, tmp_path)
    copy = tmp_path / "copy.h5"
    copy.write_bytes(pathlib.Path(dataset).read_bytes())
    run = train(config(tmp_path, "r", "train.epochs=2", "train.checkpoint_every=2", "eval.trials=3"), copy)
    assert json.loads((run / "dataset.json").read_text())["path"] == str(copy)
    assert [json.loads(line)["epoch"] for line in (run / "metrics.jsonl").read_text().splitlines()] == [1, 2]


def test_a_dataset_of_another_image_size_than_the_scene_scale_is_refused(dataset, tmp_path):
    with pytest.raises(DatasetError, match="24x32 images, but scene.image_scale=0.25 gives 120x160.*0.05"):
        train(config(tmp_path, "r", "scene.image_scale=0.25"), dataset)
    assert not (tmp_path / "r").exists()


def test_evaluation_refuses_a_network_of_another_image_size_and_a_missing_run(finished, tmp_path):
    run = copy_of(finished, tmp_path)
    with pytest.raises(ConfigError, match="scene.image_scale.*120x160.*trained on 24x32"):
        evaluate(config(tmp_path, "r", "scene.image_scale=0.25"), run, run / "eval")
    for source, problem in ((tmp_path / "missing", "does not exist"), (tmp_path / "empty", "no best checkpoint"),
                            (tmp_path / "file", "is a file")):
        if source.name == "empty":
            source.mkdir()
        elif source.name == "file":
            source.write_text("")
        with pytest.raises(CheckpointError, match=problem):
            evaluate(config(tmp_path, "r"), source, tmp_path / "out")
    assert not (run / "eval").exists() and not (tmp_path / "out").exists()
    (tmp_path / "a_file").write_text("")
    with pytest.raises(WriteError, match="evaluation folder .*a_file is a file"):
        evaluate(config(tmp_path, "r"), run, tmp_path / "a_file")


@pytest.mark.parametrize("damage", ["meta", "arrays"])
def test_a_damaged_checkpoint_is_named_with_the_way_on(dataset, finished, tmp_path, damage):
    run = copy_of(finished, tmp_path)
    for which in ("latest", "best"):
        step = run / "checkpoints" / which / "1"
        if damage == "meta":
            (step / "meta" / "metadata").write_text("{not json")
        else:
            for chunk in (step / "params" / "ocdbt.process_0" / "d").iterdir():
                chunk.write_bytes(b"damaged")
    with pytest.raises(CheckpointError, match=f"best checkpoint of {run} \\(epoch 1.*Predictor.load\\(run_dir, 'lat"):
        Predictor.load(run)
    with pytest.raises(CheckpointError, match=f"latest checkpoint of {run} \\(epoch 1.*start afresh \\(delete {run}"):
        train(config(tmp_path, "r", "train.epochs=1"), dataset)


def test_sparse_checkpoints_keep_training_and_the_best_epoch(dataset, tmp_path):
    """Checkpointing every 2 epochs changes nothing but when state is written: the same final parameters as
    checkpointing every epoch, the best checkpoint is the epoch with the lowest validation score, and a run
    resumed from a sparse checkpoint ends with the same parameters."""
    every = train(config(tmp_path, "every", "train.epochs=3"), dataset)
    sparse = train(config(tmp_path, "sparse", "train.epochs=3", "train.checkpoint_every=2"), dataset)
    _, shapes = nnx.split(nnx.eval_shape(lambda: registry.build(config(tmp_path, "x").model, (H, W),
                                                                registry.init_rngs(0))))
    a, _ = restore_params(every, shapes, "latest")
    b, meta = restore_params(sparse, shapes, "latest")
    assert meta["epoch"] == 3
    for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)):
        assert np.array_equal(np.asarray(x), np.asarray(y))
    lines = [json.loads(line) for line in (sparse / "metrics.jsonl").read_text().splitlines()]
    scores = [line.get("val/err_mm_close", float("nan")) for line in lines]
    scores = scores if all(np.isfinite(scores)) else [line["val/err_mm"] for line in lines]
    _, best_meta = restore_params(sparse, shapes, "best")
    assert best_meta["epoch"] == 1 + int(np.argmin(scores))
    with killed_before_checkpoint(3):
        train(config(tmp_path, "sparse_parts", "train.epochs=3", "train.checkpoint_every=2"), dataset)
    resumed = train(config(tmp_path, "sparse_parts", "train.epochs=3", "train.checkpoint_every=2"), dataset)
    c, _ = restore_params(resumed, shapes, "latest")
    for x, y in zip(jax.tree.leaves(b), jax.tree.leaves(c)):  # resumed from epoch 2's checkpoint: exact
        assert np.array_equal(np.asarray(x), np.asarray(y))


def test_predictor_loads_a_run_and_pickles(dataset, finished, tmp_path):
    predictor = Predictor.load(finished)
    batch = next(Dataset.open(dataset).batches("test", 1, shuffle=False))
    metres = predictor(batch["head"], batch["torso"], batch["head_angles"])
    assert metres.shape == (1, 3) and metres.dtype == np.float32
    full = predictor.predict_full(batch["head"], batch["torso"], batch["head_angles"])
    assert full["offset_heads"].shape == (1, 4, 3) and np.isclose(full["confidence"].sum(), 1, atol=1e-5)
    assert np.allclose(full["offset_heads"][0, full["head"][0]], metres[0])
    again = pickle.loads(pickle.dumps(predictor))
    assert np.array_equal(again(batch["head"], batch["torso"], batch["head_angles"]), metres)
    with pytest.raises(ValueError, match="images must be"):
        predictor(batch["head"][:, :10], batch["torso"], batch["head_angles"])
    with pytest.raises(FileNotFoundError, match="config.yaml"):
        Predictor.load(tmp_path / "nowhere")


def test_nonfinite_loss_stops_and_keeps_last_checkpoint(dataset, interrupted, tmp_path, monkeypatch):
    cfg = config(tmp_path, "r", "train.epochs=2")
    run = copy_of(interrupted, tmp_path)
    real = step_module.mph_loss

    def poisoned(*args, **kwargs):
        loss, terms = real(*args, **kwargs)
        return loss * np.nan, {**terms, "ce": terms["ce"] * np.nan}

    monkeypatch.setattr(step_module, "mph_loss", poisoned)
    with pytest.raises(NonFiniteLoss, match="epoch 2.*last good checkpoint \\(epoch 1\\)"):
        train(cfg, dataset)
    _, shapes = nnx.split(nnx.eval_shape(lambda: registry.build(cfg.model, (H, W), registry.init_rngs(0))))
    params, meta = restore_params(run, shapes, "latest")
    assert meta["epoch"] == 1 and all(np.all(np.isfinite(np.asarray(x))) for x in jax.tree.leaves(params))


DATA_PARALLEL = """
from research.env import configure
configure(host_devices=4)
import sys
sys.path.insert(0, "tests")  # as pytest puts it: test_train imports its neighbour synthetic.py
import jax, numpy as np, optax
from test_train import H, W, SMALL, make_steps, padded
from research.config import load_config
from research.data.dataset import Dataset
from research.train.step import data_mesh
assert jax.device_count() == 4, jax.devices()
cfg = load_config(None, SMALL + ["train.batch_size=8"])
batch = padded(next(Dataset.open({path!r}).batches("train", 8, shuffle=False)), 8)
results = []
for devices in (jax.devices(), jax.devices()[:1]):
    # SGD: the update is the gradient itself (Adam's first step, lr * g / |g|, turns rounding-level
    # gradients into full-size updates of random sign, so it would compare noise).
    steps, params, tx = make_steps(cfg, data_mesh(devices), optax.sgd(0.1))
    params, opt_state = steps.replicate(params), steps.replicate(tx.init(params))
    params, opt_state, sums = steps.train(params, opt_state, steps.shard_batch(batch), np.int32(0))
    results.append((jax.device_get(params), jax.device_get(sums)))
(p4, s4), (p1, s1) = results
for a, b in zip(jax.tree.leaves(p4), jax.tree.leaves(p1)):
    np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)
np.testing.assert_allclose(s4["loss"], s1["loss"], rtol=1e-5)
print("data-parallel OK")
"""


def test_four_device_step_equals_one_device_step(dataset):
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    result = subprocess.run([sys.executable, "-c", textwrap.dedent(DATA_PARALLEL.format(path=str(dataset)))],
                            cwd=root, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr[-3000:]
    assert "data-parallel OK" in result.stdout


def test_benchmark_weight_scales_only_the_benchmarks_in_the_train_loss(dataset):
    """train.benchmark_weight w: one step equals the default step on the same batch whose benchmark samples
    (label exactly 0) carry weight w, and differs from the default step on the batch as it is."""
    cfg = load_config(None, SMALL)
    mesh = data_mesh(jax.local_devices()[:1])
    batch = padded(next(Dataset.open(dataset).batches("train", 8, shuffle=False)), 8)
    bench = np.all(batch["label"] == 0, axis=1)
    assert 0 < bench.sum() < len(bench)
    graphdef, params = nnx.split(registry.build(cfg.model, (H, W), registry.init_rngs(cfg.seed)))
    params = jax.tree.map(np.array, params)  # host copies: each step below gets fresh (donated) device buffers
    tx = make_optimizer(cfg.train, 1000)
    steps = {w: Steps(graphdef, head_spec(cfg.model), tx, cfg.train.loss_k, False, jax_key(0, "noise"), mesh,
                      benchmark_weight=w) for w in (0.25, 1.0)}

    def one_step(w, manual_weight=None):
        rows = batch if manual_weight is None else {
            **batch, "weight": np.where(bench, manual_weight, 1.0).astype(np.float32)}
        s = steps[w]
        p, _, _ = s.train(s.replicate(params), s.replicate(tx.init(params)), s.shard_batch(rows), np.int32(0))
        return [np.asarray(x) for x in jax.tree.leaves(p)]

    weighted = one_step(0.25)
    for a, b in zip(weighted, one_step(1.0, manual_weight=0.25)):
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-6)  # the same sums in another order
    assert max(np.abs(a - b).max() for a, b in zip(weighted, one_step(1.0))) > 1e-4


def test_micro_batches_give_the_whole_batchs_step(dataset):
    """train.micro_batches: a step over 2 or 3 micro-batches (padding rows and benchmark weights unevenly shared
    between them, augmentation and shifts on) updates the parameters as the whole batch's step does and sums the
    same metrics, up to float summation order (dropout off: its masks are drawn per micro-batch)."""
    cfg = load_config(None, [*SMALL, "model.dropout=0.0"])
    mesh = data_mesh(jax.local_devices()[:1])
    batch = padded(next(Dataset.open(dataset).batches("train", 9, shuffle=False)), 12)  # 3 padding rows at the end
    graphdef, params = nnx.split(registry.build(cfg.model, (H, W), registry.init_rngs(cfg.seed)))
    params = jax.tree.map(np.array, params)
    tx = make_optimizer(cfg.train, 1000)

    def one_step(m):
        s = Steps(graphdef, head_spec(cfg.model), tx, cfg.train.loss_k, True, jax_key(0, "noise"), mesh, 2, 0.25, m)
        p, _, sums = s.train(s.replicate(params), s.replicate(tx.init(params)), s.shard_batch(batch), np.int32(0))
        return [np.asarray(x) for x in jax.tree.leaves(p)], jax.tree.map(np.asarray, sums)

    (whole, whole_sums), initial = one_step(1), jax.tree.leaves(params)
    assert max(np.abs(a - b).max() for a, b in zip(whole, initial)) > 1e-5  # the step moves the parameters
    for m in (2, 3):
        split, split_sums = one_step(m)
        for a, b in zip(split, whole):
            np.testing.assert_allclose(a, b, rtol=1e-4, atol=1e-6)
        for key in whole_sums:
            np.testing.assert_allclose(split_sums[key], whole_sums[key], rtol=1e-4, atol=1e-5)


def test_a_training_in_micro_batches_follows_the_whole_batch_training(dataset, tmp_path):
    """Two epochs trained with train.micro_batches=4 (dropout off) log the losses and validation errors of the
    same training with whole batches, up to float summation order; the run's config records the split."""
    lines = {}
    for m in (1, 4):
        run = train(config(tmp_path, f"m{m}", "train.epochs=2", "model.dropout=0.0", f"train.micro_batches={m}"),
                    dataset)
        lines[m] = [json.loads(line) for line in (run / "metrics.jsonl").read_text().splitlines()]
    assert "micro_batches: 4" in (tmp_path / "m4" / "config.yaml").read_text()
    for whole, split in zip(lines[1], lines[4], strict=True):
        for key in ("train/loss", "train/err_mm", "val/err_mm"):
            assert abs(whole[key] - split[key]) <= 1e-3 * abs(whole[key]), (key, whole[key], split[key])


def test_micro_batches_that_do_not_divide_the_batch_are_refused():
    with pytest.raises(ConfigError, match="train.micro_batches"):
        load_config(None, ["train.batch_size=32", "train.micro_batches=3"])
    with pytest.raises(ConfigError, match="train.micro_batches"):
        load_config(None, ["train.micro_batches=0"])


def test_a_device_out_of_memory_is_refused_naming_the_keys_that_size_it(dataset, tmp_path, monkeypatch):
    """XLA's RESOURCE_EXHAUSTED in a training becomes one refusal naming the epoch, XLA's line and the keys to
    change (train.micro_batches, train.batch_size; for an online training its buffer too); other runtime errors
    pass unchanged."""
    def exhausted(*args, **kwargs):
        raise jax.errors.JaxRuntimeError("RESOURCE_EXHAUSTED: Out of memory while trying to allocate 49.98GiB\nmore")

    monkeypatch.setattr(trainer_module, "_train_epoch", exhausted)
    with pytest.raises(trainer_module.DeviceOutOfMemory) as refused:
        train(config(tmp_path, "oom", "train.epochs=1"), dataset)
    message = str(refused.value)
    assert "ran out of memory in epoch 1" in message and "allocate 49.98GiB" in message and "more" not in message
    assert "train.micro_batches (1;" in message and "train.batch_size (8)" in message
    assert "buffer_groups" not in message and "the last good checkpoint (epoch 0) is kept" in message
    paper = load_config(pathlib.Path(__file__).resolve().parent.parent / "configs" / "paper.yaml")
    online = trainer_module.out_of_memory(jax.errors.JaxRuntimeError("RESOURCE_EXHAUSTED: x"), paper, tmp_path, 3, 2)
    assert "train.online.buffer_groups (480: the online buffer" in str(online) and "GiB)" in str(online)

    def broken(*args, **kwargs):
        raise jax.errors.JaxRuntimeError("INTERNAL: something else")

    monkeypatch.setattr(trainer_module, "_train_epoch", broken)
    with pytest.raises(jax.errors.JaxRuntimeError, match="INTERNAL"):
        train(config(tmp_path, "broken", "train.epochs=1"), dataset)


@pytest.mark.parametrize("value", ["-1", "inf", "nan"])
def test_a_negative_or_nonfinite_benchmark_weight_is_refused(value):
    with pytest.raises(ConfigError, match="train.benchmark_weight"):
        load_config(None, [f"train.benchmark_weight={value}"])


def test_random_shift_translates_each_image_by_its_own_amount():
    """Each image is its own integer translation within +-pixels, edges replicated; 0 pixels is the identity."""
    rng = np.random.default_rng(0)
    images = rng.integers(0, 255, (6, 10, 12, 3)).astype(np.float32)
    key = jax.random.key(3)
    assert np.array_equal(step_module.random_shift(images, key, 0), images)
    shifted = np.asarray(step_module.random_shift(images, key, 2))
    padded_images = np.pad(images, ((0, 0), (2, 2), (2, 2), (0, 0)), mode="edge")
    offsets = []
    for image, out in zip(padded_images, shifted):
        hits = [(dy, dx) for dy in range(5) for dx in range(5) if np.array_equal(image[dy:dy + 10, dx:dx + 12], out)]
        assert len(hits) == 1
        offsets.append(hits[0])
    assert len(set(offsets)) > 1  # the shift is drawn per image


def test_a_last_metrics_line_cut_short_is_dropped_on_resume_and_a_damaged_one_refused(interrupted, dataset,
                                                                                        tmp_path):
    run = copy_of(interrupted, tmp_path)
    metrics_path = run / "metrics.jsonl"
    whole = metrics_path.read_text()
    metrics_path.write_text('{"epoch": 1, "train/lo\n' + whole)  # a damaged line that is not the last
    with pytest.raises(trainer_module.DamagedMetrics, match="metrics.jsonl, line 1"):
        train(config(tmp_path, "r", "train.epochs=2"), dataset)
    metrics_path.write_text(whole + '{"epoch": 2, "train/lo')  # a killed job's last write, cut short
    train(config(tmp_path, "r", "train.epochs=2"), dataset)
    assert [json.loads(line)["epoch"] for line in metrics_path.read_text().splitlines()] == [1, 2]
    assert "cut short" in (run / "train.log").read_text()


def test_a_run_whose_latest_checkpoint_is_gone_is_refused_not_restarted_over_its_best(finished, dataset, tmp_path):
    run = copy_of(finished, tmp_path)
    shutil.rmtree(run / "checkpoints" / "latest")
    best = sorted(p.name for p in (run / "checkpoints" / "best").iterdir())
    with pytest.raises(CheckpointError, match="holds a best checkpoint .* but no latest one"):
        train(config(tmp_path, "r", "train.epochs=1"), dataset)
    assert sorted(p.name for p in (run / "checkpoints" / "best").iterdir()) == best


def test_a_run_directory_that_is_a_file_is_named(dataset, tmp_path):
    (tmp_path / "r").write_text("not a run")
    with pytest.raises(RunMismatch, match="is a file"):
        train(config(tmp_path, "r", "train.epochs=1"), dataset)


def test_a_checkpoint_that_cannot_be_saved_stops_the_run_in_one_line(dataset, tmp_path, monkeypatch):
    import orbax.checkpoint as ocp

    def disk_full(self, *args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(ocp.CheckpointManager, "save", disk_full)
    with pytest.raises(CheckpointError, match=r"saving the latest checkpoint \(epoch 1\) of .* failed.*"
                                              r"\[Errno 28\] No space left on device.*resume the run"):
        train(config(tmp_path, "r", "train.epochs=1"), dataset)

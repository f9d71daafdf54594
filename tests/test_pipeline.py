"""The whole slice at a tiny scale: sweep points -> data -> train -> closed-loop evaluation -> results.

One module-scoped run (a few groups at 80x60, a tiny network, one epoch, one trial per screw) checks
that every stage hands the next what it needs, that finished points are skipped, and that the
reproduce job writes its table and figures.
"""

import json

import pytest

from research.config import ConfigError, load_config
from research.model.config import TINY
from research.pipeline import dataset_key, point_dir, run_point, stage_done, stage_key
from research.reproduce import reproduce
from research.sweep import sweep_configs

SCALE = ["data.groups=6", "data.points_min=3", "data.points_max=4", "data.batch_groups=6",
         "data.val_fraction=0.2", "data.test_fraction=0.2", "scene.image_scale=0.125", *TINY,
         "train.epochs=1", "train.batch_size=4", "eval.trials=1", "eval.workers=1", "eval.gif_trials=0",
         "eval.batch=3", "control.time_limit=1.0"]


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    root = tmp_path_factory.mktemp("pipeline")
    config = root / "tiny.yaml"
    config.write_text("name: tiny\nsweep:\n  det_mph: [model.name=det_mph]\n  det_sph: [model.name=det_sph]\n")
    overrides = [*SCALE, f"run_root={root / 'runs'}", f"results_dir={root / 'results'}"]
    return config, overrides, reproduce(config, overrides)


def test_sweep_points_are_named_and_share_one_dataset(tiny_sweep):
    config, overrides, _ = tiny_sweep
    points = sweep_configs(config, overrides)
    assert [c.name for _, c in points] == ["tiny-det_mph", "tiny-det_sph"]
    assert len({dataset_key(c) for _, c in points}) == 1
    with pytest.raises(ConfigError, match="not in"):
        sweep_configs(config, overrides, only=["nope"])


def test_reproduce_writes_table_figures_and_manifest(tiny_sweep):
    _, _, out = tiny_sweep
    for name in ("table2.md", "table2.csv", "trials.csv", "fig5_gcw.png", "fig6_training.png",
                 "error_vs_distance.png", "servo_trajectories.png", "engagement.png", "README.md", "predictions_det_mph.csv",
                 "estimation_error.md", "fig_open_vs_closed_loop.png"):
        assert (out / name).exists(), name
    table = (out / "table2.md").read_text()
    assert "det_mph" in table and "det_sph" in table and "paper SR" in table
    summary = (out / "training_summary.md").read_text()  # the close-range error beside predicting zero's
    assert "predicting zero" in summary and "not logged" not in summary


def test_finished_points_are_skipped(tiny_sweep, monkeypatch):
    config, overrides, _ = tiny_sweep
    _, point = sweep_configs(config, overrides, only=["det_mph"])[0]
    marker = json.loads((point_dir(point) / "eval_done.json").read_text())
    monkeypatch.setattr("research.pipeline.ensure_dataset", lambda *a, **k: pytest.fail("re-ran a finished point"))
    assert run_point(point) == marker


def test_reproduce_only_some_points_tabulates_them_and_names_the_rest(tiny_sweep, tmp_path, monkeypatch):
    config, overrides, _ = tiny_sweep
    monkeypatch.setattr("research.pipeline.ensure_dataset", lambda *a, **k: pytest.fail("ran a point"))
    out = reproduce(config, [*overrides, f"results_dir={tmp_path}"], only=["det_mph"])
    table = (out / "table2.md").read_text()
    assert "det_mph" in table and "det_sph" not in table and "--only det_mph" in table
    assert "Not in these results (not run): det_sph." in (out / "README.md").read_text()


def test_a_bad_sweep_override_fails_before_any_work(tmp_path):
    config = tmp_path / "bad.yaml"
    config.write_text("name: bad\nsweep:\n  a: [train.epochz=3]\n")
    with pytest.raises(ConfigError, match="train.epochz"):
        reproduce(config, [f"run_root={tmp_path}"])
    assert not any(tmp_path.glob("bad-*"))
    load_config()  # the defaults are untouched


def test_a_changed_config_invalidates_only_the_stages_it_affects(tiny_sweep):
    config, overrides, _ = tiny_sweep
    _, point = sweep_configs(config, overrides, only=["det_mph"])[0]
    _, more_trials = sweep_configs(config, [*overrides, "eval.trials=2"], only=["det_mph"])[0]
    _, other_lr = sweep_configs(config, [*overrides, "train.lr=0.002"], only=["det_mph"])[0]
    assert stage_done(point, "train") and stage_done(point, "eval")
    assert stage_done(more_trials, "train") and stage_done(more_trials, "eval") is None
    assert stage_done(other_lr, "train") is None and stage_done(other_lr, "eval") is None
    _, sparse = sweep_configs(config, [*overrides, "train.checkpoint_every=5"], only=["det_mph"])[0]
    assert stage_done(sparse, "train") and stage_done(sparse, "eval")  # how often state is saved changes no result


def test_a_point_stops_after_the_stage_asked_for(tmp_path):
    config = tmp_path / "staged.yaml"
    config.write_text("name: staged\nsweep:\n  det_mph: [model.name=det_mph]\n")
    _, point = sweep_configs(config, [*SCALE, f"run_root={tmp_path / 'runs'}"], only=["det_mph"])[0]
    assert "dataset" in run_point(point, until="data") and not point_dir(point).exists()
    trained = run_point(point, until="train")
    assert stage_done(point, "train") == {**trained, "config_key": stage_done(point, "train")["config_key"]}
    assert stage_done(point, "eval") is None
    with pytest.raises(ValueError, match="until="):
        run_point(point, until="plots")


def test_ablation_figure_from_the_points_files(tiny_sweep, tmp_path):
    from research.plots import figures

    config, overrides, _ = tiny_sweep
    rows, offline = [], {}
    for name, point in sweep_configs(config, overrides):
        done = json.loads((point_dir(point) / "eval_done.json").read_text())
        rows += [{"point": name, **r} for r in done["summary"]]
        offline[name] = done["offline"]
    assert set(offline["det_mph"]) >= {"error_mm", "error_close_mm", "zero_predictor_close_mm"}
    png = figures.ablation(rows, ["det_mph", "det_sph"], "tiny", tmp_path / "ablation", "test", offline)
    assert png.exists() and png.with_suffix(".pdf").exists()


def test_a_point_identical_to_a_finished_one_adopts_its_results(tmp_path, monkeypatch):
    config = tmp_path / "twins.yaml"
    config.write_text("name: twins\nsweep:\n  base: []\n  same: []\n  other: [train.lr=0.002]\n")
    overrides = [*SCALE, "eval.trials=1", f"run_root={tmp_path / 'runs'}"]
    (_, base), (_, same), (_, other) = sweep_configs(config, overrides)
    first = run_point(base)
    import research.train.trainer as trainer

    def refuse(*args, **kwargs):
        raise RuntimeError("trained again")

    monkeypatch.setattr(trainer, "train", refuse)
    second = run_point(same)
    assert second["adopted_from"] == str(point_dir(base)) and second["summary"] == first["summary"]
    assert stage_done(same, "train")["adopted_from"] == str(point_dir(base))
    assert (point_dir(same) / "checkpoints").is_dir() and (point_dir(same) / "eval" / "trials.csv").exists()
    with pytest.raises(RuntimeError, match="trained again"):
        run_point(other)  # a different config is no twin


@pytest.mark.parametrize("config, point, data_key, eval_key", [
    ("configs/cpu_default.yaml", "det_mph", "2a5de32b275f", "73bed6975819"),
    ("configs/paper.yaml", "det_mph", "56e63ed26700", "3f69035a0525"),
    ("configs/ablation_heads.yaml", "heads4", "2a5de32b275f", "ad7e438f072a"),  # the CPU default's dataset
])
def test_committed_configs_keep_their_keys(config, point, data_key, eval_key):
    """The keys of the committed configs change only on purpose (a changed config, or `pipeline.KEY_VERSION`
    raised with the code that changes what a stage makes): a changed key silently re-runs every stage, and
    cached runs stop matching their results."""
    (_, point_config), = sweep_configs(config, only=[point])
    assert dataset_key(point_config) == data_key
    assert stage_key(point_config, "eval") == eval_key


def test_each_entry_changes_only_the_keys_of_the_stages_it_affects():
    """A model entry changes the train key, not the dataset key; a data entry both; a speed-only entry
    (`pipeline.NOT_HASHED`) neither."""
    (_, base), = sweep_configs("configs/paper.yaml", only=["det_mph"])
    (_, s2d), = sweep_configs("configs/paper.yaml", overrides=["model.stem=space_to_depth"], only=["det_mph"])
    (_, ik), = sweep_configs("configs/paper.yaml", overrides=["data.ik_batch=1500"], only=["det_mph"])
    (_, workers), = sweep_configs("configs/paper.yaml", overrides=["data.workers=1"], only=["det_mph"])
    assert dataset_key(s2d) == dataset_key(base) and stage_key(s2d, "train") != stage_key(base, "train")
    assert dataset_key(ik) != dataset_key(base) and stage_key(ik, "train") != stage_key(base, "train")
    assert dataset_key(workers) == dataset_key(base) and stage_key(workers, "eval") == stage_key(base, "eval")

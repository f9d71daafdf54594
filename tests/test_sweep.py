"""Sweeps (research/sweep.py): a failed point does not stop the others; side-by-side rounds never train one
network twice. (A sweep stopped part way and finished by a second call: tests/test_pipeline.py.)"""

import pytest

from research.config import ConfigError
from research.pipeline import stage_key
from research.sweep import run_sweep, seed_groups, sweep_configs, waves


def test_a_failed_point_is_reported_and_the_others_still_run(tmp_path, monkeypatch):
    config = tmp_path / "two.yaml"
    config.write_text("name: two\nsweep:\n  bad: [train.lr=0.002]\n  good: []\n")
    ran = []

    def fake_run_point(cfg, force=False, until="eval"):
        ran.append(cfg.name)
        if cfg.name == "two-bad":
            raise FloatingPointError("training loss is nan")
        return {"summary": [{"screw": "M6", "sr": 0.5}]}

    monkeypatch.setattr("research.pipeline.run_point", fake_run_point)
    result = run_sweep(config, [f"run_root={tmp_path}"])
    assert ran == ["two-bad", "two-good"]
    assert result.failed == {"bad": "FloatingPointError: training loss is nan"}
    assert result.rows == [{"point": "good", "screw": "M6", "sr": 0.5}]
    with pytest.raises(ValueError, match="parallel"):
        run_sweep(config, [f"run_root={tmp_path}"], parallel=0)


def test_points_that_train_the_same_network_run_in_successive_rounds(tmp_path):
    config = tmp_path / "twins.yaml"
    config.write_text("name: twins\nsweep:\n  base: []\n  other: [train.lr=0.002]\n  same: []\n"
                      "  more_trials: [eval.trials=2]\n  other_twin: [train.lr=0.002]\n")
    points = sweep_configs(config, [f"run_root={tmp_path}"])
    assert stage_key(points[0][1], "train") == stage_key(points[3][1], "train")  # eval.trials: same network
    rounds = [[name for name, _ in wave] for wave in waves(points)]
    assert rounds == [["base", "other"], ["same", "other_twin"], ["more_trials"]]


def test_the_seeds_of_one_setting_form_one_group_and_other_settings_their_own(tmp_path):
    config = tmp_path / "seeds.yaml"
    config.write_text("name: seeds\nsweep:\n  heads1: [model.name=det_sph]\n  heads4: []\n"
                      "  heads1_s1: [model.name=det_sph, seed=1]\n  heads4_s1: [seed=1]\n  lr: [train.lr=0.002]\n")
    groups = seed_groups(sweep_configs(config, [f"run_root={tmp_path}"]))
    assert groups == {"heads1": ["heads1", "heads1_s1"], "heads4": ["heads4", "heads4_s1"], "lr": ["lr"]}


def test_sweep_seeds_repeat_every_point_at_each_seed_after_the_points(tmp_path):
    """`sweep_seeds: [1, 2]` makes P_s1 and P_s2 of every point P, each P's config at that seed, in the order
    points, then seed 1's copies, then seed 2's; a bad list or a name it would repeat is refused."""
    config = tmp_path / "s.yaml"
    config.write_text("name: s\nsweep_seeds: [1, 2]\nsweep:\n  a: []\n  b: [model.name=det_sph]\n")
    points = sweep_configs(config)
    assert [n for n, _ in points] == ["a", "b", "a_s1", "b_s1", "a_s2", "b_s2"]
    configs = dict(points)
    assert (configs["b_s2"].seed, configs["b_s2"].model.name, configs["a_s1"].seed) == (2, "det_sph", 1)
    assert configs["a_s1"].name == "s-a_s1" and seed_groups(points)["a"] == ["a", "a_s1", "a_s2"]
    for bad, message in (("sweep_seeds: 1", "must be a list of integer seeds"),
                         ("sweep_seeds: [x]", "must be a list of integer seeds"),
                         ("sweep_seeds: [1]\nsweep:\n  a: []\n  a_s1: []", "also named by 'sweep_seeds'")):
        config.write_text(f"name: s\n{bad}\n" + ("" if "sweep:" in bad else "sweep:\n  a: []\n"))
        with pytest.raises(ConfigError, match=message):
            sweep_configs(config)


def test_collecting_a_sweep_adopts_finished_twins_and_runs_nothing(tmp_path, monkeypatch):
    """Points trained elsewhere become a table: a point whose twin finished is adopted, one with no finished
    twin is listed as missing, and nothing is trained, evaluated or generated."""
    from research.pipeline import mark_done, point_dir, stage_done
    from research.sweep import collect_sweep

    config = tmp_path / "heads.yaml"
    config.write_text("name: heads\nsweep:\n  base: []\n  same: []\n  other: [train.lr=0.002]\n")
    configs = dict(sweep_configs(config, [f"run_root={tmp_path}"]))
    mark_done(configs["base"], "train", {"run_dir": str(point_dir(configs["base"]))})
    mark_done(configs["base"], "eval", {"summary": [{"screw": "M6", "sr": 0.9}]})

    def no_running(*args, **kwargs):
        raise AssertionError("collecting ran a stage")

    for name in ("research.pipeline.run_point", "research.pipeline.ensure_dataset"):
        monkeypatch.setattr(name, no_running)
    result = collect_sweep(config, [f"run_root={tmp_path}"])
    assert result.rows == [{"point": "base", "screw": "M6", "sr": 0.9}, {"point": "same", "screw": "M6", "sr": 0.9}]
    assert result.missing == ["other"] and not result.failed
    assert stage_done(configs["same"], "eval")["adopted_from"] == str(point_dir(configs["base"]))
    assert not point_dir(configs["other"]).exists() and not (tmp_path / "datasets").exists()

"""Sweeps (research/sweep.py): a failed point does not stop the others; side-by-side rounds never train one
network twice. (A sweep stopped part way and finished by a second call: tests/test_pipeline.py.)"""

import pytest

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

"""The whole slice at a tiny scale: sweep points -> data -> train -> closed-loop evaluation -> results.

The session's tiny sweep (`tiny_sweep`, tests/tiny_run.py: a few groups at 80x60, a tiny network, one epoch,
one trial per screw) checks that every stage hands the next what it needs, that finished points are skipped,
that a sweep stopped part way is finished by a second call, and that the reproduce job writes its table and
figures.
"""

import csv
import json
import pathlib
import shutil
import subprocess
import sys

import pytest

from research.config import ConfigError, load_config
from research.pipeline import dataset_key, dataset_path, point_dir, run_point, stage_done, stage_key
from research.reproduce import NOTES, TABLES, remake_tables, reproduce
from research.sweep import collect_sweep, run_sweep, sweep_configs
from tiny_run import SCALE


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
                 "estimation_error.md", "fig_open_vs_closed_loop.png", "sr_tolerance.png", "sr_tolerance.pdf"):
        assert (out / name).exists(), name
    table = (out / "table2.md").read_text()
    assert "det_mph" in table and "det_sph" in table and "paper SR" in table
    assert "| timeout |" in table and "| p vs det_mph (Fisher) |" in table
    assert "< 0.5 mm for 5 consecutive 10 Hz estimates" in table  # the stopping rule, stated
    header = (out / "table2.csv").read_text().splitlines()[0].split(",")
    assert {"converged", "timeouts", "safety_stops", "p_fisher", "p_mcnemar", "paper_sr", "converge_threshold_mm",
            "converge_ticks", "time_limit_s"} <= set(header)
    assert f"{TABLES}: made by `python experiments/reproduce.py" in (out / "README.md").read_text()
    summary = (out / "training_summary.md").read_text()  # the close-range error beside predicting zero's
    assert "predicting zero" in summary and "not logged" not in summary


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("point, heads", [("det_mph", 4), ("det_sph", 1)])
def test_every_estimate_records_the_chosen_head_and_every_head(tiny_sweep, point, heads):
    """trajectories.csv: per 10 Hz estimate the chosen head (1-based), every head's confidence (summing to 1)
    and offset; the offset the servo followed is the chosen head's."""
    config, overrides, _ = tiny_sweep
    (_, point_config), = sweep_configs(config, overrides, only=[point])
    rows = read(point_dir(point_config) / "eval" / "trajectories.csv")
    assert rows and not any(f"confidence_h{heads + 1}" in key for key in rows[0])
    for r in rows:
        chosen = int(r["chosen_head"])
        confidence = [float(r[f"confidence_h{k}"]) for k in range(1, heads + 1)]
        assert 1 <= chosen <= heads and sum(confidence) == pytest.approx(1.0, abs=1e-5)
        assert confidence[chosen - 1] == max(confidence)
        for a in "xyz":
            assert float(r[f"est_{a}_mm"]) == pytest.approx(float(r[f"offset_h{chosen}_{a}_mm"]), abs=1e-6)


def test_tables_are_remade_from_trials_alone_under_the_current_rule(tiny_sweep, tmp_path, monkeypatch):
    """--tables-only reads results/<name>/trials.csv, judges a timeout that engaged (the old rule's success) a
    failure, re-makes the table and the tolerance figure, and names its command in README.md."""
    config, overrides, out = tiny_sweep
    results = tmp_path / "results"
    shutil.copytree(out, results)
    rows = read(results / "trials.csv")
    rows[0].update(reason="timeout", success="True", success_strict="True", along_mm="0.0", perpendicular_mm="0.0",
                   tilt_deg="0.0")
    with open(results / "trials.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    (results / "sr_tolerance.png").unlink()
    notes = f"{NOTES}\n\nDET-MPH leads on M4.\n"  # written by people: kept, and kept last
    (results / "README.md").write_text((results / "README.md").read_text() + "\n" + notes)
    monkeypatch.setattr("research.pipeline.ensure_dataset", lambda *a, **k: pytest.fail("ran a point"))
    remake_tables(config, [*overrides, f"results_dir={results}"])
    assert read(results / "trials.csv")[0]["success"] == "False"
    assert (results / "sr_tolerance.png").exists()
    summary = {(r["model"], r["screw"]): r for r in read(results / "table2.csv")}
    assert int(summary[(rows[0]["model"], f"M{rows[0]['screw']}")]["timeouts"]) >= 1
    readme = (results / "README.md").read_text()
    assert readme.count(TABLES) == 1 and "--tables-only` from trials.csv" in readme
    assert readme.startswith("# tiny: how these files were made")  # the rest of the manifest stays
    assert readme.endswith("--tables-only` from trials.csv.\n\n" + notes)
    before = (results / "table2.md").read_text()
    with pytest.raises(ConfigError, match="another stopping rule.*control.converge_on=every"):
        remake_tables(config, [*overrides, f"results_dir={results}", "control.converge_on=median"])
    assert (results / "table2.md").read_text() == before  # nothing rewritten


def test_reproducing_again_keeps_the_written_reading_of_the_numbers(tiny_sweep, tmp_path, monkeypatch):
    """README.md's manifest is rewritten by every run; its section NOTES, written by people, stays after it."""
    config, overrides, out = tiny_sweep
    results = tmp_path / "results"
    shutil.copytree(out, results)
    notes = f"{NOTES}\n\nDET-SPH ties on M6 (`table2.md`).\n"
    (results / "README.md").write_text("# tiny: an older manifest\n\n" + notes)
    monkeypatch.setattr("research.pipeline.ensure_dataset", lambda *a, **k: pytest.fail("ran a point"))
    reproduce(config, [*overrides, f"results_dir={results}"])
    readme = (results / "README.md").read_text()
    assert "an older manifest" not in readme and readme.count(NOTES) == 1 and readme.endswith("\n\n" + notes)


def test_the_estimation_error_script_labels_each_evaluated_point_by_name(tiny_sweep, tmp_path):
    config, overrides, _ = tiny_sweep
    script = pathlib.Path(__file__).resolve().parent.parent / "experiments" / "estimation_error.py"
    run = lambda *args: subprocess.run([sys.executable, str(script), str(config), *args],  # noqa: E731
                                       capture_output=True, text=True, timeout=600)
    done = run(*overrides, "--out", str(tmp_path / "errors"))
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "errors.md").read_text()
    assert "## det_mph" in text and "## det_sph" in text
    assert (tmp_path / "errors_fig.png").is_file() and (tmp_path / "errors.csv").is_file()
    empty = run(*[o for o in overrides if not o.startswith("run_root=")], f"run_root={tmp_path / 'none'}")
    assert empty.returncode == 1 and "no point of" in empty.stderr and "det_mph, det_sph" in empty.stderr


def test_the_start_views_script_places_each_start_again_and_lists_every_failed_one(tiny_sweep, tmp_path):
    """start_views.py: the slot's place in both views at each trial's start (inside the evaluation's view margin,
    so every border distance is at least VIEW_MARGIN), and one row per start that any model failed."""
    from research.sim.placement import VIEW_MARGIN

    config, overrides, out = tiny_sweep
    script = pathlib.Path(__file__).resolve().parent.parent / "experiments" / "start_views.py"
    done = subprocess.run([sys.executable, str(script), str(config), *overrides, "--out", str(tmp_path / "v.md")],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    lines = (tmp_path / "v.md").read_text().splitlines()
    quantiles = [line for line in lines if line.startswith("| M") and "of" not in line]
    assert quantiles and all(float(q) >= VIEW_MARGIN for line in quantiles
                             for cell in line.strip("|").split("|")[2:] for q in cell.split("/"))
    rows = read(out / "trials.csv")
    failed = {(r["screw"], r["seed"]) for r in rows if r["success"] != "True"}
    listed = {(line.split("|")[1].strip()[1:], line.split("|")[2].strip()) for line in lines
              if line.startswith("| M") and " of " in line}
    assert listed == failed


def test_points_with_different_stopping_rules_fail_before_any_work(tmp_path):
    config = tmp_path / "rules.yaml"
    config.write_text("name: rules\nsweep:\n  a: []\n  b: [model.name=det_sph, control.converge_ticks=3]\n")
    with pytest.raises(ConfigError, match="control.converge_ticks"):
        reproduce(config, [f"run_root={tmp_path}"])
    assert not any(tmp_path.glob("rules-*"))


def test_two_points_of_one_model_fail_before_any_work_naming_the_table_that_tells_them_apart(tmp_path):
    config = tmp_path / "twins.yaml"  # Table II's rows are told apart by model name alone
    config.write_text("name: twins\nsweep:\n  a: []\n  b: [train.epochs=2]\n")
    for call in (lambda: reproduce(config, [f"run_root={tmp_path}"]),
                 lambda: remake_tables(config, [f"results_dir={tmp_path / 'results'}"])):
        with pytest.raises(ConfigError, match=r"share a model.*'a', 'b'.*eval_table.py"):
            call()
    assert not any(tmp_path.glob("twins-*")) and not (tmp_path / "results").exists()


def test_finished_points_are_skipped(tiny_sweep, monkeypatch):
    config, overrides, _ = tiny_sweep
    _, point = sweep_configs(config, overrides, only=["det_mph"])[0]
    marker = json.loads((point_dir(point) / "eval_done.json").read_text())
    monkeypatch.setattr("research.pipeline.ensure_dataset", lambda *a, **k: pytest.fail("re-ran a finished point"))
    assert run_point(point) == marker


def test_a_sweep_stopped_in_its_second_point_finishes_it_on_the_next_call(tiny_sweep, tmp_path, monkeypatch):
    import research.evaluate.runner as runner
    import research.train.trainer as trainer

    config, overrides, _ = tiny_sweep
    (_, made), _ = sweep_configs(config, overrides)
    config = tmp_path / "resume.yaml"  # two trainings of one network that differ only in when they validate
    config.write_text("name: resume\nsweep:\n  a: []\n  b: [train.eval_every=2]\n")
    overrides = [*overrides, "train.epochs=2", f"data.path={dataset_path(made)}", f"run_root={tmp_path / 'runs'}"]
    (_, a), (_, b) = sweep_configs(config, overrides)
    trained, evaluated = [], []
    train_epoch, evaluate = trainer._train_epoch, runner.evaluate

    def epoch_or_stop(steps, params, opt_state, source, cfg, epoch, *rest):
        if stop_at == (cfg.name, epoch):
            raise KeyboardInterrupt  # as a machine taken back: b's first epoch is checkpointed, its second not
        trained.append((cfg.name, epoch))
        return train_epoch(steps, params, opt_state, source, cfg, epoch, *rest)

    def counted_evaluate(cfg, *args, **kwargs):
        evaluated.append(cfg.name)
        return evaluate(cfg, *args, **kwargs)

    monkeypatch.setattr(trainer, "_train_epoch", epoch_or_stop)
    monkeypatch.setattr(runner, "evaluate", counted_evaluate)
    stop_at = ("resume-b", 1)
    with pytest.raises(KeyboardInterrupt):
        run_sweep(config, overrides)
    assert trained == [("resume-a", 0), ("resume-a", 1), ("resume-b", 0)] and evaluated == ["resume-a"]
    finished = (point_dir(a) / "eval_done.json").read_text()
    assert not (point_dir(b) / "train_done.json").exists()

    trained.clear()
    evaluated.clear()
    stop_at = None
    result = run_sweep(config, overrides)
    assert trained == [("resume-b", 1)]  # b resumed from its checkpoint; a was not touched
    assert evaluated == ["resume-b"]
    assert (point_dir(a) / "eval_done.json").read_text() == finished
    epochs = [json.loads(line)["epoch"] for line in (point_dir(b) / "metrics.jsonl").read_text().splitlines()]
    assert epochs == [1, 2]
    assert not result.failed and [r["point"] for r in result.rows] == ["a"] * 3 + ["b"] * 3  # a row per screw

    trained.clear()
    evaluated.clear()
    assert run_sweep(config, overrides).rows == result.rows and trained == [] and evaluated == []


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


def finished_det_mph(tiny_sweep):
    """The module run's finished det_mph point (its config, with the module's run root)."""
    config, overrides, _ = tiny_sweep
    return sweep_configs(config, overrides, only=["det_mph"])[0][1]


def copy_dataset(made, run_root):
    """The dataset of point `made` copied to where a point of the same data under `run_root` looks for it."""
    target = pathlib.Path(run_root) / "datasets" / dataset_path(made).name
    target.parent.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(dataset_path(made), target)


def test_a_point_stops_after_the_stage_asked_for(tiny_sweep, tmp_path):
    config = tmp_path / "staged.yaml"
    config.write_text("name: staged\nsweep:\n  det_mph: [model.name=det_mph]\n")
    _, point = sweep_configs(config, [*SCALE, f"run_root={tmp_path / 'runs'}"], only=["det_mph"])[0]
    copy_dataset(finished_det_mph(tiny_sweep), tmp_path / "runs")  # the same data: made once, by the module run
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


def test_the_ablation_figure_draws_the_named_points_only(tiny_sweep, tmp_path):
    """`plot.py ablation --points`: one point of two (e.g. the seed that has run) in the table; a misspelt name is
    refused with the sweep's names."""
    config, overrides, _ = tiny_sweep
    script = pathlib.Path(__file__).resolve().parent.parent / "experiments" / "plot.py"
    run = lambda *args: subprocess.run([sys.executable, str(script), "ablation", str(config), *args],  # noqa: E731
                                       capture_output=True, text=True, timeout=600)
    kept = [o for o in overrides if not o.startswith("results_dir=")]
    done = run(*kept, f"results_dir={tmp_path}", "--points", "det_sph")
    assert done.returncode == 0, done.stderr
    points = {line.split(",")[0] for line in (tmp_path / "tiny_summary.csv").read_text().splitlines()[1:]}
    assert points == {"det_sph"} and (tmp_path / "tiny.png").is_file()
    refused = run(*kept, f"results_dir={tmp_path}", "--points", "det_mhp")
    assert refused.returncode == 1 and "has no point det_mhp (its points: det_mph, det_sph)" in refused.stderr


def test_the_ablation_figure_takes_a_closed_loop_whose_open_loop_errors_never_came_back(tiny_sweep, tmp_path):
    """A point whose eval_done.json and predictions.csv are missing (a GPU call packed it between its last trial
    and its marker) but whose closed loop ran every trial is drawn, with a note and empty open-loop cells; one
    whose closed loop did not finish is refused by name."""
    config, overrides, _ = tiny_sweep
    runs = tmp_path / "runs"
    shutil.copytree(pathlib.Path(next(o for o in overrides if o.startswith("run_root=")).split("=", 1)[1]), runs)
    kept = [o for o in overrides if not o.startswith(("results_dir=", "run_root="))]
    (name, cut), = [(n, c) for n, c in sweep_configs(config, [*kept, f"run_root={runs}"]) if n == "det_sph"]
    for path in (point_dir(cut) / "eval_done.json", point_dir(cut) / "eval" / "predictions.csv"):
        path.unlink()
    script = pathlib.Path(__file__).resolve().parent.parent / "experiments" / "plot.py"
    run = lambda: subprocess.run([sys.executable, str(script), "ablation", str(config), *kept, f"run_root={runs}",  # noqa: E731
                                  f"results_dir={tmp_path}"], capture_output=True, text=True, timeout=600)
    done = run()
    assert done.returncode == 0, done.stderr
    assert "note: point 'det_sph'" in done.stderr and "without its open-loop test error" in done.stderr
    rows = list(csv.DictReader(open(tmp_path / "tiny_summary.csv")))
    assert {r["point"] for r in rows} == {"det_mph", "det_sph"}
    assert all((r["offline_error_mm"] == "") == (r["point"] == "det_sph") for r in rows)
    collected = collect_sweep(config, [*kept, f"run_root={runs}"])  # the sweep's table says the same
    assert collected.closed_loop_only == ["det_sph"] and not collected.missing
    assert {r["point"] for r in collected.rows} == {"det_mph", "det_sph"}
    (point_dir(cut) / "eval" / "summary.json").unlink()  # the closed loop itself unfinished
    refused = run()
    assert refused.returncode == 1 and "point 'det_sph' has not been evaluated" in refused.stderr
    assert collect_sweep(config, [*kept, f"run_root={runs}"]).missing == ["det_sph"]


def test_a_point_identical_to_a_finished_one_adopts_its_results(tiny_sweep, tmp_path, monkeypatch):
    config = tmp_path / "twins.yaml"
    config.write_text("name: twins\nsweep:\n  base: []\n  same: []\n  again: []\n  other: [train.lr=0.002]\n")
    overrides = [*SCALE, "eval.trials=1", f"run_root={tmp_path / 'runs'}"]
    (_, base), (_, same), (_, again), (_, other) = sweep_configs(config, overrides)
    made = finished_det_mph(tiny_sweep)  # base's very config: the module run's det_mph, finished, copied as base
    shutil.copytree(point_dir(made), point_dir(base))
    copy_dataset(made, tmp_path / "runs")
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
    import research.pipeline as pipeline  # finished twins need no dataset (e.g. runs brought from a GPU machine)
    monkeypatch.setattr(pipeline, "ensure_dataset", lambda config: (_ for _ in ()).throw(RuntimeError("data made")))
    assert run_point(again)["summary"] == first["summary"]
    assert stage_done(again, "eval")["adopted_from"] in (str(point_dir(base)), str(point_dir(same)))


@pytest.mark.parametrize("config, point, data_key, eval_key", [
    ("configs/cpu_default.yaml", "det_mph", "9254eec8735f", "057c7aaba26b"),
    ("configs/paper.yaml", "det_mph", "0e623250c00a", "f930613c5dd5"),  # = paper_fovea.yaml fovea192_nobench
    ("configs/paper_recipe.yaml", "long256", "547905076020", "9100a642d576"),  # its file holds every split
    ("configs/ablation_heads.yaml", "heads4", "9254eec8735f", "a60f9e3df09f"),  # the CPU default's dataset
])
def test_committed_configs_keep_their_keys(config, point, data_key, eval_key):
    """The keys of the committed configs change only on purpose (a changed config, or `pipeline.KEY_VERSION`
    raised with the code that changes what a stage makes): a changed key silently re-runs every stage, and
    cached runs stop matching their results."""
    (_, point_config), = sweep_configs(config, only=[point])
    assert dataset_key(point_config) == data_key
    assert stage_key(point_config, "eval") == eval_key


def test_lighting_ranges_enter_the_keys_only_when_changed():
    """The default lighting ranges, given or not, keep the committed keys; widened ones make another dataset."""
    default = load_config("configs/paper.yaml")
    assert dataset_key(load_config("configs/paper.yaml", ["scene.lighting.gain=[0.6,1.3]"])) == dataset_key(default)
    assert dataset_key(load_config("configs/paper.yaml", ["scene.lighting.direction_jitter=1.2"])) != dataset_key(default)


COMMITTED_RUNS = sorted(d for d in pathlib.Path(__file__).resolve().parent.parent.glob("results/*/runs/*-*")
                        if (d / "eval_done.json").is_file() and not d.is_symlink())


@pytest.mark.parametrize("run", COMMITTED_RUNS, ids=lambda d: d.name)
def test_committed_gpu_runs_match_their_configs_today(run):
    """Every run directory committed under results/*/runs/ (CONFIG-POINT, brought back from a GPU) was made with
    the config its name names, as that config is now: otherwise its tables describe a recipe the repo no longer
    has, and `reproduce.py` would train the point anew instead of adopting it."""
    config_name, _, point = run.name.partition("-")
    root = pathlib.Path(__file__).resolve().parent.parent
    (_, config), = sweep_configs(root / "configs" / f"{config_name}.yaml", only=[point])
    assert json.loads((run / "eval_done.json").read_text())["config_key"] == stage_key(config, "eval")


@pytest.mark.parametrize("ablation, point", [("heads", "heads4"), ("alpha1", "alpha1_1.6"), ("alpha_others", "alpha_1.0"),
                                             ("gain", "mph_inverse_mu"), ("loss_k", "k3")])
def test_the_paper_ablations_share_their_unablated_point(ablation, point):
    """Each paper-scale ablation's unablated point is paper_ablation.yaml exactly (one training serves all five,
    adopted as a twin), on paper.yaml's validation file; its other points differ from it."""
    (_, base), = sweep_configs("configs/paper_ablation.yaml")
    (_, paper), = sweep_configs("configs/paper.yaml", only=["det_mph"])
    points = dict(sweep_configs(f"configs/paper_ablation_{ablation}.yaml"))
    assert stage_key(points[point], "eval") == stage_key(base, "eval") != stage_key(paper, "eval")
    assert dataset_key(points[point]) == dataset_key(paper)
    assert all(stage_key(c, "train") != stage_key(base, "train") for name, c in points.items() if name != point)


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
    # The online stream's settings matter to an online training only, and its batch size not to the file.
    (_, online), = sweep_configs("configs/paper_online.yaml", only=["online"])
    (_, online2), = sweep_configs("configs/paper_online.yaml", overrides=["train.online.reuse=2"], only=["online"])
    (_, file), = sweep_configs("configs/paper_online.yaml", only=["file"])
    (_, file2), = sweep_configs("configs/paper_online.yaml", overrides=["train.online.reuse=2"], only=["file"])
    assert dataset_key(online) == dataset_key(file) and stage_key(online, "train") != stage_key(file, "train")
    assert stage_key(online2, "train") != stage_key(online, "train") and stage_key(file2, "train") == stage_key(file, "train")
    (_, stream), = sweep_configs("configs/paper.yaml", overrides=["train.online.batch_groups=480"], only=["det_mph"])
    assert dataset_key(stream) == dataset_key(base) and stage_key(stream, "train") != stage_key(base, "train")

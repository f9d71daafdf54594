"""The robustness suite: its command end to end with the oracle, the pooled summary against the nominal trials,
and a condition reaching the views the estimator gets through the evaluation's runner."""

import csv
import importlib.util
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

from research.config import ConfigError, load_config
from research.evaluate import robustness
from research.evaluate.conditions import CONDITIONS
from research.evaluate.estimators import Estimate
from research.evaluate.runner import run_trials
from research.evaluate.trial import trial_specs

ROOT = pathlib.Path(__file__).resolve().parent.parent
TINY = ["eval.trials=1", "eval.workers=1", "scene.screws=[6]", "scene.image_scale=0.1"]


def command(tmp_path, *extra):
    return subprocess.run([sys.executable, str(ROOT / "experiments" / "robustness.py"), str(ROOT / "configs" / "robustness.yaml"),
                           "eval.estimator=oracle", *TINY, f"run_root={tmp_path / 'runs'}", "--out", str(tmp_path / "out"),
                           *map(str, extra)], cwd=ROOT, capture_output=True, text=True, timeout=600)


def test_the_suite_command_writes_the_report_the_figure_and_every_trial(tmp_path):
    chosen = ["encoder_bits", "calibration_drift", "screw_size"]
    done = command(tmp_path, "--conditions", *chosen)
    assert done.returncode == 0, done.stderr
    out = tmp_path / "out"
    name = "cpu_default-oracle"  # the suite's config is the CPU default's (its base), the model the oracle
    assert {p.name for p in out.iterdir()} == {f"{name}.md", f"{name}.png", f"{name}.pdf", f"{name}_trials.csv"}
    with open(out / f"{name}_trials.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    levels = [("nominal", "nominal"), ("calibration_drift", "5 mrad"), ("calibration_drift", "10 mrad"),
              ("encoder_bits", "12 bits"), ("screw_size", "M3"), ("screw_size", "M5")]
    assert [(r["condition"], r["level"]) for r in rows] == levels  # the suite's order; one trial per level
    assert [r["screw"] for r in rows] == ["6", "6", "6", "6", "3", "5"]
    assert {r["model"] for r in rows} == {"oracle"}
    report = (out / f"{name}.md").read_text()
    assert "Made by `python experiments/robustness.py" in report and "--conditions encoder_bits" in report
    for condition, level in levels:
        assert f"| {condition} | {level} |" in report
    assert "| nominal | nominal | M6 | 1 | 100% [21-100] |" in report  # the oracle converges and engages
    assert CONDITIONS["calibration_drift"].about in report
    assert (out / f"{name}.png").stat().st_size > 10_000
    first = (out / f"{name}_trials.csv").read_text()
    again = command(tmp_path, "--conditions", *chosen)  # finished levels are read back, not run again
    assert again.returncode == 0 and again.stdout.count("rows of") == len(levels)
    assert (out / f"{name}_trials.csv").read_text() == first
    shutil.rmtree(tmp_path / "runs")
    (out / f"{name}.md").unlink()
    remade = command(tmp_path, "--conditions", *chosen, "--from-trials", out / f"{name}_trials.csv")
    assert remade.returncode == 0, remade.stderr
    assert not (tmp_path / "runs").exists() and (out / f"{name}_trials.csv").read_text() == first  # nothing ran
    text = (out / f"{name}.md").read_text()
    assert "| nominal | nominal | M6 | 1 | 100% [21-100] |" in text and "Re-made from the trials file" in text


def test_a_lost_run_directory_goes_on_from_the_committed_trials_of_the_same_model(tmp_path):
    """--earlier: with the run directory gone, levels are read from an earlier trials file whose nominal trials are
    this run's; if they are not (another network, another world), every level is run again."""
    first = command(tmp_path, "--conditions", "encoder_bits")
    assert first.returncode == 0, first.stderr
    trials = tmp_path / "out" / "cpu_default-oracle_trials.csv"
    earlier = tmp_path / "earlier.csv"
    shutil.copy(trials, earlier)
    shutil.rmtree(tmp_path / "runs")
    again = command(tmp_path, "--conditions", "encoder_bits", "--earlier", earlier)
    assert again.returncode == 0, again.stderr
    assert again.stdout.count("rows of the earlier trials") == 1 and trials.read_text() == earlier.read_text()
    other = tmp_path / "other.csv"
    lines = earlier.read_text().splitlines()
    row = lines[1].split(",")
    row[lines[0].split(",").index("ce_mm")] = "9.0"  # the nominal trial of another network
    other.write_text("\n".join([lines[0], ",".join(row), *lines[2:]]) + "\n")
    shutil.rmtree(tmp_path / "runs")
    third = command(tmp_path, "--conditions", "encoder_bits", "--earlier", other)
    assert third.returncode == 0 and "rows of the earlier trials" not in third.stdout
    assert trials.read_text() == earlier.read_text()  # run again: the same trials


def test_the_suite_refuses_an_unknown_condition_and_missing_networks_in_one_line(tmp_path):
    done = command(tmp_path, "--conditions", "fog")
    assert done.returncode == 1 and done.stderr.strip().splitlines() == [
        "error: conditions ['fog'] are not in the robustness config; it has " + str(sorted(
            robustness.read_suite(ROOT / "configs" / "robustness.yaml")))]
    missing = tmp_path / "no_run"
    (tmp_path / "no_run").mkdir()
    (missing / "config.yaml").write_text("name: x\n")
    done = subprocess.run([sys.executable, str(ROOT / "experiments" / "robustness.py"), str(ROOT / "configs" / "robustness.yaml"),
                           "--run", str(missing), "--out", str(tmp_path / "out")], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 1 and done.stderr.startswith("error: ") and len(done.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists() and not (missing / "robustness").exists()  # nothing written


def test_levels_are_pooled_over_screws_and_tested_against_the_paired_nominal_trials():
    """4 nominal successes of 4; the level keeps seeds 0 and 1 on both screws and loses 2 and 3: McNemar over
    the 8 pairs (4 discordant, all against the level); a level on other screws shares no seed: no test."""
    def row(condition, level, screw, seed, success):
        return {"model": "m", "condition": condition, "level": level, "screw": screw, "seed": seed,
                "success": success, "success_strict": False, "reason": "converged", "ce_mm": 1.0, "radial_mm": 0.1}

    rows = [row("nominal", "nominal", s, k, True) for s in (4, 8) for k in range(4)]
    rows += [row("clutter", "+4", s, k, k < 2) for s in (4, 8) for k in range(4)]
    rows += [row("screw_size", "M3", 3, k, True) for k in range(4)]
    nominal, level, other = robustness.summarize(rows)
    assert (nominal["trials"], nominal["successes"], nominal["screws"], nominal["p_mcnemar"]) == (8, 8, "M4/M8", "")
    assert (level["trials"], level["successes"], level["sr"]) == (8, 4, 0.5)
    assert level["p_mcnemar"] == pytest.approx(robustness.stats.mcnemar_exact(0, 4)) == pytest.approx(0.125)
    assert (level["sr_lo"], level["sr_hi"]) == pytest.approx(robustness.stats.wilson_interval(4, 8))
    assert other["p_mcnemar"] == "" and other["screws"] == "M3"


def test_two_networks_side_by_side_are_tested_against_the_first_seed_by_seed():
    """Network b wins the level's seeds 2 and 3 that a loses (both win 0 and 1 on both screws): the paired test
    against a counts 4 discordant pairs, all for b; a, the first, has no such test; the report shows the column."""
    def row(model, condition, level, screw, seed, success):
        return {"model": model, "condition": condition, "level": level, "screw": screw, "seed": seed,
                "success": success, "success_strict": False, "reason": "converged", "ce_mm": 1.0, "radial_mm": 0.1}

    rows = [row(m, "nominal", "nominal", s, k, True) for m in "ab" for s in (4, 8) for k in range(4)]
    rows += [row(m, "light_intensity", "x3", s, k, m == "b" or k < 2) for m in "ab" for s in (4, 8) for k in range(4)]
    summary = robustness.summarize(rows)
    by = {(s["model"], s["condition"]): s for s in summary}
    assert by[("a", "light_intensity")]["p_vs_first"] == "" and by[("b", "nominal")]["p_vs_first"] == 1.0
    assert by[("b", "light_intensity")]["p_vs_first"] == pytest.approx(robustness.stats.mcnemar_exact(4, 0))
    assert by[("a", "light_intensity")]["p_mcnemar"] == pytest.approx(0.125)
    text = robustness.markdown(summary, rows, "cmd", "rule")
    assert "| b p vs a |" in text and "| light_intensity | x3 | M4/M8 | 8 | 50% [" in text


def test_side_by_side_trials_files_hold_one_network_each(tmp_path):
    """--from-trials with one file per --run relabels each file's trials as its run's network; a file of two
    networks, or a count that does not match the runs, is refused by name."""
    spec = importlib.util.spec_from_file_location("robustness_job", ROOT / "experiments" / "robustness.py")
    job = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(job)
    one = {"condition": "nominal", "level": "nominal", "screw": 4, "seed": 0, "success": True,
           "success_strict": False, "reason": "converged", "ce_mm": 1.0, "radial_mm": 0.1}
    files = []
    for name, models in (("a", ["det_mph"]), ("b", ["det_mph"]), ("ab", ["x", "y"])):
        files.append(tmp_path / f"{name}.csv")
        files[-1].write_text(robustness.stats.to_csv([{**one, "model": m} for m in models]))
    models = [robustness.Model(label, None) for label in ("paper-det_mph", "paper_light-det_mph")]
    rows = job.trials_of([str(files[0]), str(files[1])], models)
    assert [r["model"] for r in rows] == ["paper-det_mph", "paper_light-det_mph"]
    with pytest.raises(ConfigError, match="ab.csv: holds the trials of"):
        job.trials_of([str(files[0]), str(files[2])], models)
    with pytest.raises(ConfigError, match="3 files for 2 models"):
        job.trials_of([str(f) for f in files], models)


class MeanBrightness:
    """Uses the images: records the head view's mean brightness, answers with the truth."""

    uses_images = True
    seen: list = []

    def __init__(self, worker: int) -> None:
        pass

    def __call__(self, head, torso, head_angles, true_offset, fovea=None):
        self.seen.append(float(np.asarray(head[:len(true_offset)]).mean()))
        return Estimate(np.asarray(true_offset))


def test_a_transform_reaches_the_views_the_estimator_gets_through_the_runner():
    config = load_config(overrides=[*TINY, "control.time_limit=0.6"])
    specs = trial_specs(config.eval, [6])
    brightness = []
    for transform in (None, CONDITIONS["light_intensity"].level(0.25).transform):
        MeanBrightness.seen = []
        run_trials(config, MeanBrightness, "m", specs, transform=transform)
        brightness.append(MeanBrightness.seen[0])
    assert brightness[1] < 0.5 * brightness[0]


def test_the_suite_trials_a_sweeps_trained_network_and_keys_its_rows_on_the_checkpoint(tiny_sweep, tmp_path):
    """A one-point sweep trained at a tiny scale (the session's tiny sweep's DET-MPH point, copied): the suite
    labels the rows with the point, keeps each level's rows in the point's run directory and reads them back on a
    second run; the key of the rows changes with the bytes of the network's best checkpoint (a retrained network
    is trialled anew)."""
    from research.sweep import sweep_configs
    from tiny_run import SCALE

    sweep = tmp_path / "tiny.yaml"
    sweep.write_text("name: tiny\nsweep:\n  det_mph: [model.name=det_mph]\n")
    overrides = [*SCALE, "scene.screws=[6]", "control.time_limit=0.6", f"run_root={tmp_path / 'runs'}"]
    (_, point), = sweep_configs(sweep, overrides)
    tiny_config, tiny_overrides, _ = tiny_sweep
    (_, trained), = sweep_configs(tiny_config, tiny_overrides, only=["det_mph"])
    shutil.copytree(pathlib.Path(trained.run_root) / trained.name, tmp_path / "runs" / point.name)

    def suite():
        return subprocess.run([sys.executable, str(ROOT / "experiments" / "robustness.py"),
                               str(ROOT / "configs" / "robustness.yaml"), *overrides, "--sweep", str(sweep),
                               "--conditions", "encoder_bits", "--out", str(tmp_path / "out")],
                              cwd=ROOT, capture_output=True, text=True, timeout=600)

    done = suite()
    assert done.returncode == 0, done.stderr
    with open(tmp_path / "out" / "tiny_trials.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["model"], r["condition"], r["level"]) for r in rows] == [
        ("det_mph", "nominal", "nominal"), ("det_mph", "encoder_bits", "12 bits")]
    run = tmp_path / "runs" / "tiny-det_mph"
    kept = sorted(p.parent.name for p in (run / "robustness").glob("*/trials.csv"))
    assert [k.split("-")[0] for k in kept] == ["encoder_bits_12bits", "nominal_nominal"]
    assert suite().stdout.count("rows of") == 2
    model = robustness.Model("det_mph", point, run)
    before = model.fingerprint()
    file = next(p for p in sorted((run / "checkpoints" / "best").rglob("*")) if p.is_file())
    file.write_bytes(file.read_bytes() + b"\n")  # other bytes, as a retraining leaves
    assert model.fingerprint() != before


class CountedOracle:
    """An estimator factory (picklable, so worker processes can build it) that notes the process of each build."""

    def __init__(self, log: pathlib.Path) -> None:
        self.log = log

    def __call__(self, worker: int):
        import os

        from research.evaluate.estimators import OracleEstimator

        with open(self.log, "a") as f:
            f.write(f"{os.getpid()}\n")
        return OracleEstimator()


def test_levels_share_worker_processes_that_build_the_estimator_once_and_change_no_trial(tmp_path):
    """The suite's levels run in one set of worker processes (runner.trial_workers): over three calls each
    process builds the estimator once, and the trials equal those of the same call run in this process."""
    from research.evaluate.runner import trial_workers

    config = load_config(overrides=[*TINY, "eval.trials=2", "eval.workers=2", "control.time_limit=0.6"])
    specs = trial_specs(config.eval, [6])
    log = tmp_path / "builds.txt"
    with trial_workers(config) as pool:
        pooled = [run_trials(config, CountedOracle(log), "o", specs, pool=pool)[0] for _ in range(3)]
    builds = log.read_text().split()
    assert 1 <= len(builds) <= 2 and len(set(builds)) == len(builds)  # at most one build per process
    one_process = load_config(overrides=[*TINY, "eval.trials=2", "control.time_limit=0.6"])
    alone, _ = run_trials(one_process, CountedOracle(tmp_path / "alone.txt"), "o", specs)
    assert all(rows == alone for rows in pooled)

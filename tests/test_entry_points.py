"""The entry points as a user meets them: a refusal is one line 'error: ...' with exit status 1 (the
traceback on request), and `generate.py` neither mixes nor silently discards an interrupted dataset."""

import json
import pathlib
import shutil
import subprocess
import sys


from research import cli
from research.config import ConfigError, load_config, to_yaml
from research.data.dataset import Dataset, DatasetWriter, partial_path
from research.sweep import sweep_configs

ROOT = pathlib.Path(__file__).resolve().parent.parent
TINY_DATA = ["data.groups=4", "data.points_min=2", "data.points_max=2", "data.batch_groups=2",
             "scene.image_scale=0.125"]


def run(script, *args):
    return subprocess.run([sys.executable, str(ROOT / "experiments" / script), *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)


def test_a_refusal_is_one_line_and_its_traceback_comes_on_request(tmp_path):
    missing = tmp_path / "no_run"
    done = run("evaluate.py", "--run", missing)
    assert done.returncode == 1 and done.stdout == ""
    assert done.stderr.strip().splitlines() == [f"error: run directory {missing} does not exist"]
    assert not missing.exists()  # no eval/ folder left behind
    asked = run("evaluate.py", "--run", missing, "--traceback")
    assert asked.returncode == 1 and asked.stderr.startswith("Traceback")
    assert asked.stderr.strip().splitlines()[-1].endswith(f"CheckpointError: run directory {missing} does not exist")


def test_the_traceback_variable_keeps_tracebacks_and_other_errors_keep_theirs(monkeypatch, capsys):
    monkeypatch.setattr(sys, "excepthook", sys.__excepthook__)
    monkeypatch.setenv("RESEARCH_TRACEBACK", "1")
    cli.parse(cli.parser("test"), [])
    assert sys.excepthook is sys.__excepthook__
    monkeypatch.delenv("RESEARCH_TRACEBACK")
    cli.parse(cli.parser("test"), [])
    assert sys.excepthook is cli.refusal_in_one_line
    cli.refusal_in_one_line(ConfigError, ConfigError("config key 'x': bad"), None)
    assert capsys.readouterr().err == "error: config key 'x': bad\n"
    try:
        raise KeyError("a bug")
    except KeyError as err:
        cli.refusal_in_one_line(KeyError, err, err.__traceback__)
    assert capsys.readouterr().err.startswith("Traceback")


def _partial(path, overrides):
    """The partial file a generation of `overrides` killed after one of its groups leaves (its attributes
    as the generator writes them)."""
    config = load_config(None, overrides)
    attrs = {"config_yaml": to_yaml(config), "seed": config.seed, "provenance_json": "{}", "nominal_mjcf": "",
             "ee_frame": "ee", "preprocessing": "", "groups_total": config.data.groups}
    writer = DatasetWriter(path, 60, 80, attrs)
    writer.close()


def test_generate_neither_resumes_another_configs_partial_nor_discards_one_unasked(tmp_path):
    out = tmp_path / "d.h5"
    _partial(out, [*TINY_DATA, "seed=0"])
    before = partial_path(out).read_bytes()
    unasked = run("generate.py", *TINY_DATA, "seed=0", "--out", out)
    assert unasked.returncode == 1 and unasked.stderr.strip().splitlines() == [
        f"error: {partial_path(out)} holds an interrupted generation: continue it with --resume, or discard it "
        "with --fresh"]
    other = run("generate.py", *TINY_DATA, "seed=1", "--out", out, "--resume")
    assert other.returncode == 1 and other.stderr.strip().splitlines() == [
        f"error: {partial_path(out)} (0/4 groups) was begun with another config (seed 0 -> 1): resume it with "
        "the config it was begun with, or delete it (generate.py --fresh) to start afresh"]
    assert partial_path(out).read_bytes() == before and not out.exists()


def test_generate_into_a_directory_is_refused_before_any_group_is_made(tmp_path):
    done = run("generate.py", *TINY_DATA, "--out", tmp_path)
    assert done.returncode == 1 and done.stderr.strip().splitlines() == [
        f"error: dataset path {tmp_path} is a directory: give a file name (e.g. {tmp_path / 'data.h5'})"]


def test_generate_writes_a_complete_dataset_from_the_command_line(tmp_path):
    out = tmp_path / "tiny.h5"
    result = run("generate.py", "configs/cpu_default.yaml", "data.groups=2", "data.points_min=2", "data.points_max=2",
                 "data.batch_groups=2", "scene.image_scale=0.125", "--out", out)
    assert result.returncode == 0, result.stderr[-2000:]
    assert Dataset.open(out).array("label").shape[1] == 3
    made = out.read_bytes()
    again = run("generate.py", "configs/cpu_default.yaml", "data.groups=2", "--out", out)
    assert again.returncode == 1 and again.stderr.strip().splitlines() == [
        f"error: {out} exists: give another --out, or replace it with --fresh"]
    assert out.read_bytes() == made  # a complete dataset is never replaced unasked


def test_eval_table_compares_two_trainings_of_one_model_under_their_labels(tmp_path):
    """--labels names each trials file's model, so two runs of det_mph get a paired comparison (here the second
    times out in every M8 trial the first won: as many discordant pairs, all one way); a wrong count is refused."""
    lines = (ROOT / "results" / "cpu_learning_curve" / "trials.csv").read_text().splitlines()
    header, rows = lines[0].split(","), [line.split(",") for line in lines[1:]]
    column = {name: header.index(name) for name in ("screw", "success", "success_strict", "reason")}
    won = [row for row in rows if row[column["screw"]] == "8" and row[column["success"]] == "True"]
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    a.write_text("\n".join(lines) + "\n")
    for row in won:
        row[column["success"]] = row[column["success_strict"]] = "False"
        row[column["reason"]] = "timeout"
    b.write_text("\n".join([lines[0], *map(",".join, rows)]) + "\n")
    done = run("eval_table.py", "--trials", a, b, "--labels", "first", "second", "--out", tmp_path / "t")
    assert done.returncode == 0, done.stderr
    paired = (tmp_path / "t_paired.csv").read_text().splitlines()
    assert len(won) > 0 and any(line.startswith("first,second,M8,30,") and f",{len(won)},0," in line
                                for line in paired), paired
    refused = run("eval_table.py", "--trials", a, b, "--labels", "first")
    assert refused.returncode == 1 and refused.stderr.strip() == "error: 1 labels for 2 trials files: name one label per file"


def _write_metrics(run_dir: pathlib.Path, errors_mm: list[float], *overrides: str) -> None:
    """A run of paper_online.yaml's point named by `run_dir` (trained with `overrides`): its config.yaml, and a
    metrics.jsonl with one record an epoch, as the trainer writes them (the fields the samples figure reads)."""
    point = run_dir.name.removeprefix("paper_online-")
    (_, config), = sweep_configs("configs/paper_online.yaml", [f"run_root={run_dir.parent}", *overrides], only=[point])
    run_dir.mkdir(parents=True)
    (run_dir / "config.yaml").write_text(to_yaml(config))
    lines = [{"epoch": i + 1, "train/samples_seen": 1000 * (i + 1), "train/groups_seen": 60 * (i + 1),
              "val/err_mm_close": e, "val/err_mm": 3 * e, "train/err_mm_close": e, "val/zero_err_mm_close": 6.5,
              "samples_per_s": 100.0} for i, e in enumerate(errors_mm)]
    (run_dir / "metrics.jsonl").write_text("".join(json.dumps(line) + "\n" for line in lines))


def test_the_samples_figure_draws_the_named_points_only_and_refuses_unknown_ones(tmp_path):
    _write_metrics(tmp_path / "paper_online-file_40", [2.0, 1.8])
    _write_metrics(tmp_path / "paper_online-online_40", [1.9, 1.5])
    _write_metrics(tmp_path / "paper_online-online_40_dense4", [1.0, 0.9])   # another val file: left out
    out = tmp_path / "fig" / "online_vs_file"
    done = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}",
               "--points", "online_40", "file_40", "--out", out)
    assert done.returncode == 0, done.stderr
    assert out.with_suffix(".png").exists() and out.with_suffix(".pdf").exists()
    rows = [line.split("|")[1].strip() for line in out.with_suffix(".md").read_text().splitlines()
            if line.startswith("| ") and not line.startswith("| run")]
    assert rows == ["online_40", "file_40"]
    refused = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "--points", "onlin_40")
    assert refused.returncode == 1 and "has no point onlin_40" in refused.stderr
    unfinished = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "--points", "online_long")
    assert unfinished.returncode == 1 and "online_long has no metrics.jsonl" in unfinished.stderr


def test_the_samples_figure_refuses_a_run_of_another_config_naming_what_differs(tmp_path):
    """With --as-trained it is drawn instead, and what differs is named under the table."""
    _write_metrics(tmp_path / "paper_online-online_40", [1.9, 1.5], "train.loss_k=3")
    refused = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "--points", "online_40",
                  "--out", tmp_path / "fig")
    assert refused.returncode == 1 and "train.loss_k 3.0 -> 1.0" in refused.stderr, refused.stderr
    done = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "train.loss_k=3",
               "--points", "online_40", "--out", tmp_path / "fig")
    assert done.returncode == 0, done.stderr
    assert "Trained otherwise" not in (tmp_path / "fig.md").read_text()
    as_trained = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "--points", "online_40",
                     "--out", tmp_path / "fig", "--as-trained")
    assert as_trained.returncode == 0, as_trained.stderr
    assert "- online_40: train.loss_k 3.0 -> 1.0" in (tmp_path / "fig.md").read_text()


def test_the_samples_figure_puts_online_runs_against_gpu_minutes_from_the_benchmark(tmp_path):
    """--bench: each online run at its own recipe's row (online_40: batch 32, reuse 4, 60 groups a batch, 240x320),
    2000 samples at 100 samples/s alone = 0.3 min; a run with no row, or trained from the file, is refused."""
    _write_metrics(tmp_path / "paper_online-online_40", [1.9, 1.5])
    _write_metrics(tmp_path / "paper_online-file_40", [2.0, 1.8])
    row = {"resolution": "240x320", "batch": 32, "reuse": 4.0, "batch_groups": 60, "online_samples_s": 100.0}
    bench = tmp_path / "online_train.json"
    bench.write_text(json.dumps({"card": "test", "command": "-", "rows": [row]}))
    out = tmp_path / "fig" / "minutes"
    done = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "--points", "online_40",
               "--bench", bench, "--out", out)
    assert done.returncode == 0, done.stderr
    line = next(x for x in out.with_suffix(".md").read_text().splitlines() if x.startswith("| online_40 "))
    assert line.rstrip().endswith("| 100 | 0.3 |")
    refused = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "--points", "file_40",
                  "--bench", bench, "--out", out)
    assert refused.returncode == 1 and "file_40 does not train online" in refused.stderr
    bench.write_text(json.dumps({"card": "test", "command": "-", "rows": [{**row, "batch": 256}]}))
    missing = run("plot.py", "samples", "configs/paper_online.yaml", f"run_root={tmp_path}", "--points", "online_40",
                  "--bench", bench, "--out", out)
    assert missing.returncode == 1 and "no row for point online_40" in missing.stderr


def test_a_disk_that_refuses_writes_stops_generate_in_one_line_and_nothing_is_marked_complete(tmp_path):
    """A file-size limit (`ulimit -f`: writes fail with EFBIG, as on a full disk) at half a whole file's size.
    h5py reports most such failures only as ignored exceptions; the writer still stops at the first one."""
    whole = tmp_path / "whole.h5"
    assert run("generate.py", *TINY_DATA, "--out", whole).returncode == 0
    limit = whole.stat().st_size // 2
    out = tmp_path / "cut.h5"
    code = (f"import resource, runpy, sys; resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit})); "
            f"sys.argv = sys.argv[1:]; runpy.run_path(sys.argv[0], run_name='__main__')")
    done = subprocess.run([sys.executable, "-c", code, str(ROOT / "experiments" / "generate.py"), *TINY_DATA,
                           "--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=600)
    errors = [line for line in done.stderr.replace("\r", "\n").splitlines()
              if line.strip() and not line.startswith("generate:") and "GLFW" not in line and "warn" not in line]
    assert done.returncode == 1 and len(errors) == 1, done.stderr[-3000:]
    assert errors[0].startswith(f"error: writing {partial_path(out)} failed ([Errno 27] File too large)")
    assert not out.exists()


def test_collect_keeps_trajectories_gzipped_and_the_readers_take_them(tmp_path):
    """What a GPU call brings back lands in the run root with its trajectories compressed (the results travel
    with every device call), and every reader finds them under the plain name. An evaluation's decimals are
    kept to 6 significant digits, signs too; names, integers and empty fields, and a recording's trajectories
    (which stopping rules are replayed on), come back exactly."""
    import tarfile

    from research import files
    from research.evaluate import stats

    rows = [{"model": "det_mph", "screw": 8, "seed": s, "time_s": 0.1 * s, "true_x_mm": 1.5 + s / 3,
             "confidence_h1": 2.8e-08 * s, "true_z_mm": -3.1e-05 * s, "stop_ce_mm": "" if s else 0.123456} for s in range(3)]
    made = tmp_path / "made" / "demo-det_mph"
    for folder in ("eval", "eval/recording"):
        (made / folder).mkdir(parents=True)
        (made / folder / "trajectories.csv").write_text(stats.to_csv(rows))
    archive = tmp_path / "out" / "campaign.tar.gz"
    archive.parent.mkdir()
    with tarfile.open(archive, "w:gz") as tar:
        tar.add(made, arcname="demo-det_mph")
    done = run("gpu/collect.py", archive, "--run-root", tmp_path / "runs")
    assert done.returncode == 0, done.stderr
    kept = tmp_path / "runs" / "demo-det_mph" / "eval" / "trajectories.csv"
    assert not kept.exists() and kept.with_name("trajectories.csv.gz").is_file() and files.csv_file(kept).is_file()
    original = files.read_csv(made / "eval" / "trajectories.csv")
    for back, sent in zip(files.read_csv(kept), original, strict=True):
        assert [back[k] for k in ("model", "screw", "seed")] == [sent[k] for k in ("model", "screw", "seed")]
        for key in ("time_s", "true_x_mm", "true_z_mm", "confidence_h1", "stop_ce_mm"):
            assert (back[key] == sent[key] == "") or abs(float(back[key]) - float(sent[key])) <= 5e-6 * abs(
                float(sent[key])) and (float(back[key]) < 0) == (float(sent[key]) < 0)
    assert files.read_csv(kept.parent / "recording" / "trajectories.csv") == original


def test_a_finished_evaluation_collected_after_a_running_one_leaves_no_partial_rows(tmp_path):
    """A wait packed a closed loop while it ran (eval/partial/ rows), the next packed it finished: after both are
    collected the run directory holds the finished evaluation only, as on the device."""
    import tarfile

    made = tmp_path / "made" / "demo-det_mph"
    (made / "eval" / "partial").mkdir(parents=True)
    (made / "eval" / "partial" / "trials_worker0.csv").write_text("seed\n1\n")
    archives = [tmp_path / "first.tar.gz", tmp_path / "second.tar.gz"]
    with tarfile.open(archives[0], "w:gz") as tar:
        tar.add(made, arcname="demo-det_mph")
    shutil.rmtree(made / "eval" / "partial")  # the closed loop finishes: its rows move into trials.csv
    (made / "eval" / "trials.csv").write_text("seed\n1\n")
    (made / "eval_done.json").write_text("{}")
    with tarfile.open(archives[1], "w:gz") as tar:
        tar.add(made, arcname="demo-det_mph")
    for archive in archives:
        assert run("gpu/collect.py", archive, "--run-root", tmp_path / "runs").returncode == 0
    kept = tmp_path / "runs" / "demo-det_mph"
    assert (kept / "eval" / "trials.csv").is_file() and not (kept / "eval" / "partial").exists()


def test_collect_routes_each_configs_runs_to_its_own_run_root(tmp_path):
    """A campaign over two configs comes back as one archive: --route puts each config's run directories where
    its results are made; the campaign's own logs and unrouted runs go to --run-root; the device's lock files stay
    behind."""
    import tarfile

    made = tmp_path / "made"
    for name in ("campaign/logs", "paper-det_sph/eval", "paper_ablation_heads-heads1/eval"):
        (made / name).mkdir(parents=True)
        (made / name / "x.txt").write_text(name)
    (made / "paper_ablation_heads-heads1.lock").write_text("")
    archive = tmp_path / "campaign.tar.gz"
    with tarfile.open(archive, "w:gz") as tar:
        for name in ("campaign", "paper-det_sph", "paper_ablation_heads-heads1", "paper_ablation_heads-heads1.lock"):
            tar.add(made / name, arcname=name)
    done = run("gpu/collect.py", archive, "--run-root", tmp_path / "paper",
               "--route", f"paper_ablation_heads={tmp_path / 'ablations'}")
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in (tmp_path / "paper").iterdir()) == ["campaign", "paper-det_sph"]
    assert sorted(p.name for p in (tmp_path / "ablations").iterdir()) == ["paper_ablation_heads-heads1"]  # no lock
    refused = run("gpu/collect.py", archive, "--route", "paper_ablation_heads")
    assert refused.returncode == 1 and "write CONFIG=DIR" in refused.stderr


def test_collecting_another_campaign_keeps_the_earlier_campaigns_folder(tmp_path):
    """Two waits of one campaign replace its campaign/ folder in place; a second campaign's archive moves the
    first's aside to campaign.1/ (its driver log and suite reports are not lost)."""
    import tarfile

    def archive(name: str, command: str, log: str) -> pathlib.Path:
        made = tmp_path / name / "campaign" / "logs"
        made.mkdir(parents=True)
        (made.parent / "driver.log").write_text(f"[campaign] {command} from 17:05:12\n{log}")
        (made / "run.txt").write_text(log)
        path = tmp_path / f"{name}.tar.gz"
        with tarfile.open(path, "w:gz") as tar:
            tar.add(made.parent, arcname="campaign")
        return path

    first = [archive("a1", "configs/paper.yaml det_mph", "running"), archive("a2", "configs/paper.yaml det_mph", "done")]
    second = archive("b", "configs/paper_ablation_heads.yaml heads6", "heads6")
    for path in (*first, second):
        assert run("gpu/collect.py", path, "--run-root", tmp_path / "runs").returncode == 0
    runs = tmp_path / "runs"
    assert sorted(p.name for p in runs.iterdir()) == ["campaign", "campaign.1"]
    assert (runs / "campaign.1" / "logs" / "run.txt").read_text() == "done"
    assert "heads6" in (runs / "campaign" / "driver.log").read_text()

"""Figures from files the jobs wrote.

    python experiments/plot.py fig5 [CONFIG]              GCW weight per head (Fig. 5) -> results/figures/fig5_gcw
    python experiments/plot.py ablation CONFIG           SR/CE per sweep point -> results/ablations/<name>* (or
                                                         results_dir/<name>*, e.g. results/ablations_paper/);
                                                         --points P ... only these (e.g. one seed of two)
    python experiments/plot.py dataset CONFIG            dataset overview -> results/figures/dataset_overview
    python experiments/plot.py training CONFIG           Fig. 6 and a per-epoch summary of every point that has
                                                         metrics (finished or not) -> results/<name>/
    python experiments/plot.py samples CONFIG            close-range validation error against training samples
                                                         seen, per point -> results/<name>/error_vs_samples
                                                         (.png, .pdf and .md); --points P ... draws only these
                                                         (e.g. runs validated on the same file), --out STEM
                                                         writes STEM.{png,pdf,md} instead; --bench ONLINE.json
                                                         (bench_online.py's) adds a panel against GPU minutes;
                                                         --as-trained takes runs trained otherwise than the
                                                         config says now, naming what differs under the table

(`reproduce.py` draws Table II, Fig. 6 and the error-vs-distance figure of its experiment itself.)
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import json  # noqa: E402
import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402

from research import cli  # noqa: E402
from research.config import load_config  # noqa: E402
from research.evaluate import estimation_error, stats  # noqa: E402
from research.pipeline import closed_loop_only, point_dir  # noqa: E402
from research.plots import figures  # noqa: E402
from research.reproduce import point_errors, training_summary_markdown  # noqa: E402
from research.runs import check_config, trained_card, trained_on, training_differences  # noqa: E402
from research.sweep import seed_groups, sweep_configs, write_table  # noqa: E402


def chosen_points(points: list, names: list[str] | None, config: str) -> list:
    """The sweep's (name, config) pairs named in `names`, in that order (all of them, in sweep order, for None)."""
    if not names:
        return points
    by_name = dict(points)
    unknown = [name for name in names if name not in by_name]
    if unknown:
        sys.exit(f"error: {config} has no point {', '.join(unknown)} (its points: {', '.join(by_name)})")
    return [(name, by_name[name]) for name in names]


def evaluated(name: str, config, path: str) -> dict:
    """A point's evaluation summary: its eval_done.json, or, where only that marker is missing, the summary of a
    closed loop that ran all its trials (`closed_loop_only`; without the open-loop test error, which a GPU call cut
    short did not bring back: said on stderr)."""
    done = point_dir(config) / "eval_done.json"
    if done.exists():
        return json.loads(done.read_text())
    if (closed := closed_loop_only(config)) is not None:
        print(f"note: point '{name}': {done} missing, but its closed loop ran all {closed['trials']} trials: shown "
              "without its open-loop test error", file=sys.stderr)
        return closed
    sys.exit(f"error: point '{name}' has not been evaluated ({done} missing): run the sweep first "
             f"(or `sweep.py {path} --collect` to adopt finished twins), or leave it out with --points")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("figure", choices=["fig5", "ablation", "dataset", "training", "samples"])
    p.add_argument("config", nargs="?", default=None)
    p.add_argument("overrides", nargs="*")
    p.add_argument("--points", nargs="+", default=None, help="ablation, samples: only these points, in this order")
    p.add_argument("--out", default=None, help="samples: write OUT.{png,pdf,md} (default results/<name>/error_vs_samples)")
    p.add_argument("--bench", default=None, metavar="ONLINE.json",
                   help="samples: bench_online.py's rows, for a panel against GPU minutes (each run at the online "
                        "rate of the row with its batch, reuse and groups per batch)")
    p.add_argument("--as-trained", action="store_true",
                   help="samples: plot a run whose config.yaml differs from its point's config too, naming the "
                        "entries that differ under the table (default: refuse it)")
    cli.add_traceback_flag(p)
    args = p.parse_args()
    cli.one_line_refusals(args)
    source = "python experiments/plot.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    if args.figure == "fig5":
        config = load_config(args.config, args.overrides)
        print(figures.gcw_weights(config.model, pathlib.Path("results/figures/fig5_gcw"), source))
    elif args.figure == "ablation":
        base = load_config(args.config, args.overrides)
        points = chosen_points(sweep_configs(args.config, args.overrides), args.points, args.config)
        rows, offline, trials = [], {}, {}
        for name, config in points:
            summary = evaluated(name, config, args.config)
            trials[name] = stats.read_rows([point_dir(config) / "eval" / "trials.csv"])
            rows += [{"point": name, **r, **{f"offline_{k}": v for k, v in summary.get("offline", {}).items()}}
                     for r in stats.summarize(trials[name])]
            if "offline" in summary:
                offline[name] = summary["offline"]
        out = pathlib.Path(base.results_dir or "results/ablations") / base.name  # e.g. results/ablations_paper
        machines = {m for _, c in points if (m := trained_on(pathlib.Path(c.run_root) / c.name))}
        preamble = (f"Made by `{source}` from the points of `python experiments/sweep.py {args.config}` "
                    f"(trained on: {'; '.join(sorted(machines)) or 'unknown'}). Trials per screw: {base.eval.trials}; "
                    "offline_* columns: open-loop test-split error in mm (close: |d| < 16 mm; zero_predictor: "
                    "the error of always predicting zero).")
        write_table(rows, out.with_name(base.name + "_summary.csv"), preamble)
        shown, names, shown_offline, seeds = figures.pool_seeds(rows, offline, trials, seed_groups(points))
        cards = sorted({card for _, c in points if (card := trained_card(pathlib.Path(c.run_root) / c.name))})
        title = f"{base.name}: {base.eval.trials} trials per screw, trained on {' / '.join(cards) or 'unknown'}"
        print(figures.ablation(shown, names, title, out, source, shown_offline, seeds))
        errors = {name: point_errors(config) for name, config in points}
        errors_md = out.with_name(base.name + "_estimation_error.md")
        errors_md.write_text(estimation_error.markdown(errors, source))
        print(errors_md)
    elif args.figure == "training":
        base = load_config(args.config, args.overrides)
        runs = {c.model.name: pathlib.Path(c.run_root) / c.name / "metrics.jsonl" for _, c in sweep_configs(args.config, args.overrides)}
        runs = {name: path for name, path in runs.items() if path.exists()}
        if not runs:
            sys.exit(f"error: no point of {args.config} has a metrics.jsonl under {base.run_root}/")
        out = pathlib.Path(base.results_dir or f"results/{base.name}")
        print(figures.training_curves(runs, out / "fig6_training", source))
        (out / "training_summary.md").write_text(training_summary_markdown(runs, source))
        print(out / "training_summary.md")
    elif args.figure == "samples":
        base = load_config(args.config, args.overrides)
        points = dict(sweep_configs(args.config, args.overrides))
        named = [name for name, _ in chosen_points(list(points.items()), args.points, args.config)] if args.points else []
        runs = {name: pathlib.Path(points[name].run_root) / points[name].name / "metrics.jsonl"
                for name in named or points}
        missing = [name for name in named if not runs[name].exists()]
        if missing:
            sys.exit(f"error: point {', '.join(missing)} has no metrics.jsonl under {base.run_root}/: train it first")
        runs = {name: path for name, path in runs.items() if path.exists()}  # all points: the trained ones
        if not runs:
            sys.exit(f"error: no point of {args.config} has a metrics.jsonl under {base.run_root}/")
        remedy = "plot it with the overrides it was trained with (its config.yaml), or pass --as-trained"
        otherwise = {}  # a run of another config (its config.yaml) is refused, naming what differs, or drawn as trained
        for name, path in runs.items():
            if args.as_trained:
                otherwise[name] = training_differences(path.parent, points[name], remedy)
            else:
                check_config(path.parent, points[name], remedy)
        stem = pathlib.Path(args.out) if args.out else pathlib.Path(base.results_dir or f"results/{base.name}") / "error_vs_samples"
        stem.parent.mkdir(parents=True, exist_ok=True)
        rates = online_rates(args.bench, {name: points[name] for name in runs}) if args.bench else None
        print(figures.error_vs_samples(runs, stem, source, rates))
        stem.with_suffix(".md").write_text(figures.samples_summary(runs, source, rates, otherwise))
        print(stem.with_suffix(".md"))
    else:
        from research.plots.dataset import dataset_overview
        from research.pipeline import dataset_path

        config = load_config(args.config, args.overrides)
        print(dataset_overview(dataset_path(config), pathlib.Path("results/figures/dataset_overview"), source))


def online_rates(bench: str, configs: dict) -> dict[str, float]:
    """Online samples/s alone on the card of each online run, from the bench_online.py row of its recipe
    (resolution, batch, reuse, groups per batch); a run without such a row is refused by name."""
    from research.data.online import online_plan

    rows = json.loads(pathlib.Path(bench).read_text())["rows"]
    rates = {}
    for name, config in configs.items():
        if config.train.source != "online":
            sys.exit(f"error: --bench: point {name} does not train online")
        plan = online_plan(config)
        want = (f"{plan.image_shape[0]}x{plan.image_shape[1]}", config.train.batch_size, config.train.online.reuse,
                plan.batch_groups)
        match = [r for r in rows if (r["resolution"], r["batch"], r["reuse"], r["batch_groups"]) == want]
        if not match:
            sys.exit(f"error: --bench {bench} has no row for point {name} (resolution, batch, reuse, groups per "
                     f"batch = {want})")
        rates[name] = match[0]["online_samples_s"]
    return rates


if __name__ == "__main__":
    main()

"""The robustness suite: closed-loop trials of trained networks under conditions training never saw.

    python experiments/robustness.py SUITE.yaml [key=value ...] --sweep CONFIG.yaml [--conditions NAME ...]
    python experiments/robustness.py SUITE.yaml [key=value ...] --run RUN_DIR [--run RUN_DIR ...] [--conditions ...]
    python experiments/robustness.py SUITE.yaml eval.estimator=oracle [key=value ...] [--conditions ...]

SUITE.yaml's `robustness:` maps condition names (research/evaluate/conditions.py) to their levels. The models:
every point of a sweep config (runs/<name>-<point>/, each trialled under its point's config), or run directories
(each under its own config.yaml), or the oracle (under SUITE.yaml's config); the overrides apply to each. Writes
<out>/<name>.md (SR with its Wilson interval and CE per condition and level, beside the nominal), <name>.png/.pdf
(the figure) and <name>_trials.csv (every trial); <name>: the sweep config's name, the run directory's, or
<config name>-oracle. A level's trials are kept in the run directory (robustness/): a stopped suite goes on;
--earlier takes the levels of an earlier report's trials file when its nominal trials are this run's.
--from-trials FILE runs nothing: the report and the figure are re-made from FILE (a committed <name>_trials.csv),
the models (for the stopping rule the report states) named as above. With one FILE per --run (each a suite of
one network, e.g. a network trained otherwise beside the default one, trialled in the same worlds), the report
sets them side by side, each file's trials under its run's label, with a paired test against the first.
"""

from research.env import configure

configure()

import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

from research import cli  # noqa: E402
from research.config import ConfigError, load_config  # noqa: E402
from research.evaluate import conditions, robustness, stats  # noqa: E402
from research.evaluate.runner import model_label  # noqa: E402
from research.plots.robustness import plot_suite  # noqa: E402
from research.provenance import provenance  # noqa: E402
from research.sweep import sweep_configs  # noqa: E402


def suite_models(args) -> tuple[str, list[robustness.Model]]:
    """(the report's name, the models) from the command line (see the module docstring)."""
    if args.sweep and args.run:
        raise ConfigError("give --sweep or --run, not both")
    if args.sweep:
        models = [robustness.Model(point, config, pathlib.Path(config.run_root) / config.name)
                  for point, config in sweep_configs(args.sweep, args.overrides)]
        return load_config(args.sweep, args.overrides).name, models
    if args.run:
        runs = [pathlib.Path(r) for r in args.run]
        configs = [load_config(run / "config.yaml", args.overrides) for run in runs]
        names = [model_label(c) for c in configs]
        labels = names if len(set(names)) == len(names) else [run.name for run in runs]
        if len(set(labels)) < len(labels):
            raise ConfigError(f"--run: the run directories {[str(r) for r in runs]} share a name; the report labels "
                              "each network by its model, else by its run directory's name")
        return "+".join(run.name for run in runs), [robustness.Model(label, c, run)
                                                    for label, c, run in zip(labels, configs, runs)]
    config = load_config(args.config, args.overrides)
    if config.eval.estimator != "oracle":
        raise ConfigError("name the networks (--sweep CONFIG or --run RUN_DIR), or give eval.estimator=oracle")
    return f"{config.name}-{model_label(config)}", [robustness.Model(model_label(config), config)]


def trials_of(files: list[str], models: list[robustness.Model]) -> list[dict]:
    """The rows of the trials file, or of one file per model (each of one network, relabelled as its model)."""
    paths = [pathlib.Path(f) for f in files]
    if len(paths) == 1:
        return stats.read_rows(paths)
    if len(paths) != len(models):
        raise ConfigError(f"--from-trials: {len(paths)} files for {len(models)} models: give one file, or one per --run")
    rows = []
    for path, model in zip(paths, models):
        mine = stats.read_rows([path])
        labels = sorted({r["model"] for r in mine})
        if len(labels) != 1:
            raise ConfigError(f"--from-trials {path}: holds the trials of {labels or 'no model'}; side by side, each "
                              "file must hold one network's")
        rows += [{**r, "model": model.label} for r in mine]
    return rows


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--sweep", default=None, help="a sweep config whose trained points are the models")
    p.add_argument("--run", action="append", default=[], help="a trained run directory (repeatable)")
    p.add_argument("--conditions", nargs="+", default=None, help="only these conditions of SUITE.yaml")
    p.add_argument("--out", default="results/robustness", help="folder of the report, figure and trials")
    p.add_argument("--name", default=None, help="file name of the report (default: see above)")
    p.add_argument("--earlier", default=None,
                   help="an earlier report's <name>_trials.csv: its levels are not run again if its nominal trials "
                        "of the model are this run's (the same network; e.g. after its run directory was lost)")
    p.add_argument("--from-trials", nargs="+", default=None,
                   help="a report's <name>_trials.csv: re-make its report and figure from it, running nothing "
                        "(or one such file per --run, each of one network: side by side)")
    args = p.parse_args()
    cli.one_line_refusals(args)
    if args.config is None or "=" in args.config:
        sys.exit("error: give the robustness config (e.g. configs/robustness.yaml) first")
    levels = conditions.levels(robustness.read_suite(args.config), args.conditions)
    name, models = suite_models(args)
    name = args.name or name
    rule = robustness.stopping_rule(models)
    command = "python experiments/robustness.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    out = pathlib.Path(args.out)
    trials = [out / f"{name}_trials.csv"]
    if args.from_trials:
        if args.earlier:
            sys.exit("error: --from-trials runs nothing: it takes no --earlier")
        rows = trials_of(args.from_trials, models)
        trials = [pathlib.Path(f) for f in args.from_trials]
        how = "Re-made from the trials file" + ("s" if len(trials) > 1 else "") + ", no trial run"
    else:
        start = time.perf_counter()
        rows = robustness.run_suite(models, levels, earlier=stats.read_rows([args.earlier]) if args.earlier else ())
        machine = provenance()["machine"]
        how = (f"Ran on {machine['host']} ({machine['cpus']} CPUs, {machine['cpu_model']}; jax on "
               f"{machine['jax_devices']}) in {(time.perf_counter() - start) / 60:.1f} min (levels read back from "
               "earlier runs take no time)")
    out.mkdir(parents=True, exist_ok=True)
    if not args.from_trials:
        trials[0].write_text(stats.to_csv(rows))
    summary = robustness.summarize(rows)
    text = robustness.markdown(summary, rows, command, rule)
    text += f"\n{how}. Every trial: {', '.join(f'`{t.name}`' for t in trials)}. Figure: `{name}.png`.\n"
    (out / f"{name}.md").write_text(text)
    print(plot_suite(summary, out / name, source=command))
    print(text)


if __name__ == "__main__":
    main()

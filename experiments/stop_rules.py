"""SR and CE under other stopping rules, replayed from evaluations that recorded every estimate's outcome.

    python experiments/stop_rules.py [CONFIG.yaml] [key=value ...] --evals DIR [DIR ...] [--labels A B ...]
        [--thresholds 0.5 1 2 ...] [--ticks 1 3 5 ...] [--on every median] --out results/stop_rules/NAME

Each DIR is an evaluation's output folder (trials.csv, trajectories.csv; or, for a run stopped early, the finished
batches in DIR/partial/), best one made with `control.converge_threshold=0` (or its recording/ folder, made with
`eval.record_whole_trials`), whose trials never converge and so answer every rule (`research.evaluate.stopping`);
a rule that some trial of a DIR cannot answer is left out for that model. Rules: every threshold (mm) with every
count of estimates, applied to each of those estimates ('every') or to their per-axis median ('median';
`control.converge_on`). Writes OUT.csv (per rule, model and screw: SR with its Wilson interval, how the trials
ended, CE), OUT.md (the command, then one row per rule) and OUT.png/.pdf (SR against the threshold, per model).
Choose a rule on evaluations whose seeds the reported table does not use (e.g. eval.seed_offset=2000000), then
state it beside that table. --labels names the model of each DIR (default: its rows' own `model`).
"""

import pathlib
import shlex
import sys

from research import cli, files
from research.evaluate import stats
from research.evaluate.runner import finished_batches
from research.evaluate.stopping import StopRule, sweep
from research.plots.figures import stop_rules as plot_stop_rules


def read_eval(folder: pathlib.Path, label: str | None) -> tuple[list[dict], list[dict]]:
    """One evaluation's trial rows and trajectory rows (of a run stopped early: its finished lockstep batches in
    `folder`/partial/), relabelled to `label` if given."""
    if not (folder / "trials.csv").exists() and list((folder / "partial").glob("trials_worker*.csv")):
        print(f"note: {folder} has no trials.csv: the finished batches in {folder / 'partial'}", file=sys.stderr)
        trials, traces = finished_batches(folder / "partial")
    else:
        trials, traces = stats.read_rows([folder / "trials.csv"]), files.read_csv(folder / "trajectories.csv")
    if label is not None:
        trials = [{**r, "model": label} for r in trials]
        traces = [{**r, "model": label} for r in traces]
    return trials, traces


def markdown(rows: list[dict], command: str) -> str:
    """One row per rule: per model and screw, SR (timeouts), then CE mean."""
    cells = [(r["model"], r["screw"]) for r in rows]
    columns = list(dict.fromkeys(cells))
    rules = list(dict.fromkeys(r["rule"] for r in rows))
    by_key = {(r["rule"], r["model"], r["screw"]): r for r in rows}
    lines = [f"Made by `{command}`.", "",
             "Per rule (|estimate| below the threshold for that many estimates in a row, xN, or the per-axis median "
             "of the last N estimates below it, medianN), model and screw: SR, "
             "then (timeouts) and the CE mean in mm. Replayed from trials that never stopped on their own "
             "(`research.evaluate.stopping`).", "",
             "| rule | " + " | ".join(f"{m} {s}" for m, s in columns) + " |",
             "|---|" + "---|" * len(columns)]
    for rule in rules:
        row = []
        for model, screw in columns:
            s = by_key.get((rule, model, screw))
            row.append("-" if s is None else f"{100 * s['sr']:.0f}% ({s['timeouts']}) {s['ce_mean_mm']:.2f}")
        lines.append(f"| {rule} | " + " | ".join(row) + " |")
    mean_sr = {rule: sum(float(r["sr"]) for r in rows if r["rule"] == rule) / len(columns) for rule in rules
               if sum(r["rule"] == rule for r in rows) == len(columns)}
    if mean_sr:
        best = max(mean_sr, key=mean_sr.get)
        lines += ["", f"Highest SR averaged over every model and screw above: **{best}** ({100 * mean_sr[best]:.0f}%; "
                      f"the servo's default, 0.5mm x5: {100 * mean_sr.get('0.5mm x5', float('nan')):.0f}%)."]
    return "\n".join(lines) + "\n"


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--evals", nargs="+", required=True, help="evaluation folders (trials.csv, trajectories.csv)")
    p.add_argument("--labels", nargs="+", default=None, help="the model label of each folder, in order")
    p.add_argument("--thresholds", nargs="+", type=float, default=[0.5, 1.0, 1.5, 2.0, 3.0, 4.0], help="mm")
    p.add_argument("--ticks", nargs="+", type=int, default=[1, 3, 5, 10], help="estimates in a row")
    p.add_argument("--on", nargs="+", default=["every"], choices=["every", "median"],
                   help="below the threshold: each of the last estimates, or their median")
    p.add_argument("--out", required=True, help="output path without suffix, e.g. results/stop_rules/cpu")
    args, config = cli.parse(p)
    labels = args.labels or [None] * len(args.evals)
    if len(labels) != len(args.evals):
        sys.exit(f"error: --labels names {len(labels)} models for {len(args.evals)} evaluation folders")
    try:
        rules = [StopRule(t * 1e-3, n, on) for on in args.on for n in args.ticks for t in args.thresholds
                 if not (on == "median" and n == 1)]  # the median of one estimate is the estimate
        trials, traces = [], []
        for folder, label in zip(args.evals, labels):
            t, tr = read_eval(pathlib.Path(folder), label)
            trials, traces = trials + t, traces + tr
        rows = sweep(trials, traces, rules, config.eval)
    except FileNotFoundError as err:
        sys.exit(f"error: no file {err.filename}")
    except ValueError as err:
        sys.exit(f"error: {err}")
    if not rows:
        sys.exit("error: no rule could be replayed on these evaluations: evaluate with control.converge_threshold=0")
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    command = "python experiments/stop_rules.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    out.with_suffix(".csv").write_text(stats.to_csv(rows))
    out.with_suffix(".md").write_text(markdown(rows, command))
    plot_stop_rules(rows, out, command)
    print(out.with_suffix(".md").read_text())


if __name__ == "__main__":
    main()

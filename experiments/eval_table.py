"""Table II (SR with 95% Wilson interval, how the trials ended, strict SR, CE mean +- std and median per model and
screw) from trial rows, each re-judged under the current rule with the config's bit (`research.evaluate.trial.rejudge`).

    python experiments/eval_table.py [CONFIG.yaml] [key=value ...] --trials A/trials.csv [B/trials.csv ...]
        [--labels A B ...] [--out results/tables/table2]

Writes OUT.csv and OUT.md and prints the Markdown; with several models, the first is tested against each other
one per screw (two-sided Fisher exact test, the exact McNemar test on the seeds both ran, and the Wilcoxon
signed-rank test of their paired CEs), and OUT_paired.csv holds the paired comparison (SR difference, discordant
seeds, McNemar p, median CE difference, Wilcoxon p). --labels names the
model of each trials file (default: its rows' own `model`), e.g. two trainings of one model.
"""

import pathlib
import shlex
import sys

from research import cli
from research.evaluate import stats
from research.evaluate.trial import rejudge


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--trials", nargs="+", required=True, help="trials.csv files written by experiments/evaluate.py")
    p.add_argument("--labels", nargs="+", default=None, help="the model label of each trials file, in order")
    p.add_argument("--out", default="results/tables/table2")
    args, config = cli.parse(p)
    try:
        rows = rejudge(stats.read_labelled_rows(args.trials, args.labels), config.eval)
    except ValueError as err:
        sys.exit(f"error: {err}")
    models = list(dict.fromkeys(r["model"] for r in rows))
    summary = stats.against(stats.summarize(rows), rows, models[0])
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    command = "python experiments/eval_table.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    table = f"Made by `{command}`.\n\n" + stats.table_markdown(summary, stats.comparison_columns(models[0]))
    out.with_suffix(".csv").write_text(stats.to_csv(summary))
    out.with_suffix(".md").write_text(table)
    print(table)
    paired = [{"a": models[0], "b": other, **c} for other in models[1:]
              for c in stats.paired_comparison(rows, models[0], other)]
    if paired:
        path = out.with_name(out.name + "_paired.csv")
        path.write_text(stats.to_csv(paired))
        print(path.read_text())


if __name__ == "__main__":
    main()

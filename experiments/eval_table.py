"""Table II (SR with 95% Wilson interval, strict SR, CE mean +- std per model and screw) from trial rows.

    python experiments/eval_table.py --trials A/trials.csv [B/trials.csv ...] [--out results/tables/table2]

Writes OUT.csv and OUT.md and prints the Markdown; with several models, also OUT_paired.csv: the first
model against each other one on the seeds both ran (SR difference, exact McNemar p-value).
"""

import argparse
import pathlib

from research.evaluate import stats


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--trials", nargs="+", required=True, help="trials.csv files written by experiments/evaluate.py")
    p.add_argument("--out", default="results/tables/table2")
    args = p.parse_args()
    rows = stats.read_rows(args.trials)
    summary = stats.summarize(rows)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.with_suffix(".csv").write_text(stats.to_csv(summary))
    out.with_suffix(".md").write_text(stats.table_markdown(summary))
    print(stats.table_markdown(summary))
    models = list(dict.fromkeys(r["model"] for r in rows))
    paired = [{"a": models[0], "b": other, **c} for other in models[1:]
              for c in stats.paired_comparison(rows, models[0], other)]
    if paired:
        path = out.with_name(out.name + "_paired.csv")
        path.write_text(stats.to_csv(paired))
        print(path.read_text())


if __name__ == "__main__":
    main()

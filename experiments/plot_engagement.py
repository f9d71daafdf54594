"""The engagement figure from evaluations' trial rows (one trials.csv per model, same seeds).

    python experiments/plot_engagement.py [CONFIG.yaml] [key=value ...] --trials A/trials.csv [B/trials.csv ...]
        [--labels A B ...] [--out results/figures/engagement.png]

--labels names the model of each trials file in the legend (default: its rows' own `model`), e.g. two trainings
of one model.
"""

import sys

from research import cli
from research.evaluate.stats import read_labelled_rows
from research.evaluate.trial import bit_for
from research.plots.engagement import plot_engagement


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--trials", nargs="+", required=True, help="trials.csv files written by experiments/evaluate.py")
    p.add_argument("--labels", nargs="+", default=None, help="the model label of each trials file, in order")
    p.add_argument("--out", default="results/figures/engagement.png")
    args, config = cli.parse(p)
    try:
        rows = read_labelled_rows(args.trials, args.labels)
    except ValueError as err:
        sys.exit(f"error: {err}")
    bits = {size: bit_for(size, config.eval) for size in sorted({r["screw"] for r in rows})}
    print(plot_engagement(rows, bits, args.out, source="experiments/plot_engagement.py " + " ".join(sys.argv[1:])))


if __name__ == "__main__":
    main()

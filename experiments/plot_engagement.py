"""The engagement figure from evaluations' trial rows (one trials.csv per model, same seeds).

    python experiments/plot_engagement.py [CONFIG.yaml] [key=value ...] --trials A/trials.csv [B/trials.csv ...]
        [--out results/figures/engagement.png]
"""

from research import cli
from research.evaluate.stats import read_rows
from research.evaluate.trial import bit_for
from research.plots.engagement import plot_engagement


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--trials", nargs="+", required=True, help="trials.csv files written by experiments/evaluate.py")
    p.add_argument("--out", default="results/figures/engagement.png")
    args, config = cli.parse(p)
    rows = read_rows(args.trials)
    bits = {size: bit_for(size, config.eval) for size in sorted({r["screw"] for r in rows})}
    print(plot_engagement(rows, bits, args.out, source="experiments/plot_engagement.py " + " ".join(args.trials)))


if __name__ == "__main__":
    main()

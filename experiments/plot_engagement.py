"""The engagement figure from an evaluation's trial rows (one or more trials.csv, e.g. one per model).

    python experiments/plot_engagement.py [CONFIG.yaml] [key=value ...] --trials A/trials.csv [B/trials.csv ...]
        [--out results/figures/engagement.png]
"""

import csv  # noqa: I001
import pathlib

from research import cli
from research.evaluate.trial import bit_for
from research.plots.engagement import plot_engagement


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--trials", nargs="+", required=True, help="trials.csv files written by experiments/evaluate.py")
    p.add_argument("--out", default="results/figures/engagement.png")
    args, config = cli.parse(p)
    rows = [r for path in args.trials for r in csv.DictReader(pathlib.Path(path).open())]
    for r in rows:
        r["success"] = r["success"] == "True"
    screws = sorted({int(r["screw"]) for r in rows})
    bits = {size: bit_for(size, config.eval) for size in screws}
    print(plot_engagement(rows, bits, args.out, source="experiments/plot_engagement.py " + " ".join(args.trials)))


if __name__ == "__main__":
    main()

"""Closed-loop evaluation: servo trials per screw for one estimator; table, figure and GIF.

    python experiments/evaluate.py [CONFIG.yaml] [key=value ...] --run RUN_DIR [--out DIR]
    python experiments/evaluate.py [CONFIG.yaml] eval.estimator=oracle [eval.oracle_noise=0.001] [--out DIR]

RUN_DIR holds a trained network (experiments/train.py). Writes trials.csv, trajectories.csv, summary.csv,
table.md and trials.gif into DIR (default: RUN_DIR/eval, or runs/<name>/eval for the oracle), then draws
engagement.png/.pdf from trials.csv.
"""

from research.env import configure

configure()

import json  # noqa: E402
import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402

from research import cli  # noqa: E402
from research.evaluate.runner import evaluate  # noqa: E402
from research.evaluate.stats import read_rows  # noqa: E402
from research.evaluate.trial import bit_for  # noqa: E402
from research.plots.engagement import plot_engagement  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--run", default=None, help="run directory of the trained network (eval.estimator=model)")
    p.add_argument("--out", default=None, help="output directory")
    args, config = cli.parse(p)
    if config.eval.estimator == "model" and args.run is None:
        sys.exit("error: --run RUN_DIR is needed unless eval.estimator=oracle")
    out = pathlib.Path(args.out) if args.out else pathlib.Path(args.run or pathlib.Path(config.run_root) / config.name) / "eval"
    result = evaluate(config, args.run, out)
    command = "python experiments/evaluate.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    bits = {size: bit_for(size, config.eval) for size in config.scene.screws}
    plot_engagement(read_rows([out / "trials.csv"]), bits, out / "engagement", source=command)
    print((out / "table.md").read_text())
    print(json.dumps({k: v for k, v in result.items() if k != "summary"}))


if __name__ == "__main__":
    main()

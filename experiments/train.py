"""Train the network of a config on a dataset file (resumes if the run directory has a checkpoint).

    python experiments/train.py [CONFIG.yaml] [dotted.key=value ...] --dataset PATH

Writes runs/<name>/: config.yaml, train_provenance.json, dataset.json, train.log, metrics.jsonl,
checkpoints/{latest,best}. A run directory holding a training of another config or dataset is refused
(train under another name= or delete it to start afresh).
"""

from research.env import configure

configure()

from research import cli  # noqa: E402
from research.train.trainer import train  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--dataset", required=True, help="dataset file written by experiments/generate.py")
    args, config = cli.parse(p)
    print(train(config, args.dataset))


if __name__ == "__main__":
    main()

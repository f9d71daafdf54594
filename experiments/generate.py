"""Generate a dataset of measurement groups (paper Sec. II-D) into an HDF5 file.

    python experiments/generate.py configs/cpu_default.yaml [key=value ...] [--out FILE] [--resume]

Default output: runs/datasets/<content hash>.h5 (shared by every run with the same scene/data/seed).
"""

from research.env import configure

configure()

import pathlib  # noqa: E402

from research import cli  # noqa: E402
from research.data.generate import generate  # noqa: E402
from research.pipeline import dataset_path  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--out", default=None, help="dataset file (default: cached by content hash)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run's .partial file")
    args, config = cli.parse(p)
    path = pathlib.Path(args.out) if args.out else dataset_path(config)
    print(generate(config, path, resume=args.resume))


if __name__ == "__main__":
    main()

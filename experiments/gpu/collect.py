"""Unpack what GPU calls brought back (`<config name>.tar.gz` from run_points.py) into the run root.

    python experiments/gpu/collect.py FILE.tar.gz [...] [--run-root runs]

Afterwards `python experiments/reproduce.py configs/paper.yaml` finds every point finished and writes
results/paper/ from these files (it trains and evaluates nothing again).
"""

import argparse
import pathlib
import tarfile


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("archives", nargs="+")
    p.add_argument("--run-root", default="runs")
    args = p.parse_args()
    root = pathlib.Path(args.run_root)
    root.mkdir(parents=True, exist_ok=True)
    for archive in args.archives:
        with tarfile.open(archive) as tar:
            tar.extractall(root, filter="data")
        print(f"{archive} -> {root}")


if __name__ == "__main__":
    main()

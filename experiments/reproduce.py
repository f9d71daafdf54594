"""Reproduce the paper's main experiment at a config's scale: data, every model, trials, table, figures.

    python experiments/reproduce.py configs/cpu_default.yaml [key=value ...] [--force] [--only POINT ...]

Writes results/<name>/ (table2.md, figures, README.md with the command, machine and wall time).
"""

from research.env import configure

configure()

from research import cli  # noqa: E402
from research.reproduce import reproduce  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--force", action="store_true", help="re-run points that already finished")
    p.add_argument("--only", nargs="+", default=(), help="just these sweep points (e.g. those a GPU run finished)")
    args, _ = cli.parse(p)
    print(reproduce(args.config, args.overrides, force=args.force, only=args.only))


if __name__ == "__main__":
    main()

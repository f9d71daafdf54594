"""Reproduce the paper's main experiment at a config's scale: data, every model, trials, table, figures.

    python experiments/reproduce.py configs/cpu_default.yaml [key=value ...] [--force] [--only POINT ...]
    python experiments/reproduce.py configs/paper.yaml --tables-only

Writes results/<name>/ (table2.md, figures, README.md with the command, machine and wall time).
--tables-only runs nothing: it re-judges results/<name>/trials.csv under the current rule and re-makes
table2.md/.csv, sr_tolerance and engagement from it (README.md names the command).
"""

from research.env import configure

configure()

import sys  # noqa: E402

from research import cli  # noqa: E402
from research.reproduce import remake_tables, reproduce  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--force", action="store_true", help="re-run points that already finished")
    p.add_argument("--only", nargs="+", default=(), help="just these sweep points (e.g. those a GPU run finished)")
    p.add_argument("--tables-only", action="store_true",
                   help="re-make Table II and its figures from results/<name>/trials.csv, running nothing")
    args, _ = cli.parse(p)
    if args.tables_only:
        if args.force or args.only:
            sys.exit("error: --tables-only takes neither --force nor --only (it runs nothing)")
        try:
            print(remake_tables(args.config, args.overrides))
        except (FileNotFoundError, ValueError) as err:
            sys.exit(f"error: {err}")
        return
    print(reproduce(args.config, args.overrides, force=args.force, only=args.only))


if __name__ == "__main__":
    main()

"""Run every point of a config's `sweep:` (or one with --only) and collect a summary table.

    python experiments/sweep.py configs/ablation_heads.yaml [key=value ...] [--only P ...] [--force] [--parallel N]

Each point runs dataset -> train -> evaluate into runs/<name>-<point>/; finished points are skipped.
The summary goes to runs/<name>/sweep_summary.{csv,md}.
"""

from research.env import configure

configure()

import pathlib  # noqa: E402

from research import cli  # noqa: E402
from research.sweep import run_sweep, write_table  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--only", nargs="*", default=[], help="run only these points")
    p.add_argument("--force", action="store_true", help="re-run finished points")
    p.add_argument("--parallel", type=int, default=1, help="points run at once, in separate processes")
    args, config = cli.parse(p)
    rows = run_sweep(args.config, args.overrides, force=args.force, parallel=args.parallel, only=args.only)
    out = pathlib.Path(config.run_root) / config.name / "sweep_summary.csv"
    write_table(rows, out)
    print(out.with_suffix(".md").read_text() if rows else "no rows")


if __name__ == "__main__":
    main()

"""Run every point of a config's `sweep:` (or some with --only) and collect a summary table.

    python experiments/sweep.py configs/ablation_heads.yaml [key=value ...] [--only P ...] [--force] [--parallel N]
    python experiments/sweep.py configs/paper_ablation_heads.yaml run_root=results/ablations_paper/runs --collect

Each point runs dataset -> train -> evaluate into runs/<name>-<point>/ (research/sweep.py): finished stages
are skipped and an interrupted dataset or training resumes, so a sweep that was stopped is finished by the
same command. `--parallel N` runs N points at a time in separate processes, on a CPU's cores or side by side
on one GPU where they fit in its memory. The summary of the finished points goes to
runs/<name>/sweep_summary.{csv,md}; `python experiments/plot.py ablation CONFIG` then draws the figure and
writes the table under results/. Exits with status 1, naming them, if any point failed.
`--collect` runs nothing: it tables the points that finished (e.g. trained on a GPU and collected into the run
root), adopting finished twins as a run would, and names the points not yet run.
"""

from research.env import configure

configure()

import pathlib  # noqa: E402
import sys  # noqa: E402

from research import cli  # noqa: E402
from research.sweep import collect_sweep, run_sweep, write_table  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--only", nargs="*", default=[], help="run only these points")
    p.add_argument("--force", action="store_true", help="re-run finished points")
    p.add_argument("--parallel", type=int, default=1, help="points run at once, in separate processes")
    p.add_argument("--collect", action="store_true", help="run nothing: table the finished points, adopt twins")
    args, config = cli.parse(p)
    if args.parallel < 1:
        p.error(f"--parallel must be >= 1, got {args.parallel}")
    if args.collect and args.force:
        p.error("--collect runs nothing, so --force has nothing to re-run")
    if args.collect:
        result = collect_sweep(args.config, args.overrides, only=args.only)
    else:
        result = run_sweep(args.config, args.overrides, force=args.force, parallel=args.parallel, only=args.only)
    out = pathlib.Path(config.run_root) / config.name / "sweep_summary.csv"
    write_table(result.rows, out)
    print(out.with_suffix(".md").read_text() if result.rows else "no finished point")
    if result.closed_loop_only:
        print("closed loop only (all trials ran; the eval marker and open-loop test error did not come back): "
              + " ".join(result.closed_loop_only))
    if result.missing:
        print("not yet run: " + " ".join(result.missing))
    if result.failed:
        sys.exit("error: points failed (run the same command again to retry them): "
                 + "; ".join(f"{name}: {error}" for name, error in result.failed.items()))


if __name__ == "__main__":
    main()

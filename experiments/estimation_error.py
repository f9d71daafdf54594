"""Estimation error open loop (test split) against closed loop (the servo's estimates), per evaluated sweep point.

    python experiments/estimation_error.py CONFIG [key=value ...] [--out results/<name>/estimation_error]

Writes OUT.md, OUT.csv and OUT_fig.{png,pdf} (`research/evaluate/estimation_error.py`: per true-distance bin, and
what the servo believed where it stopped) for every point of the config whose evaluation has finished, labelled
by point name, so that two trainings of one model (e.g. with and without the fovea) stand side by side.
`reproduce.py` writes the same for its models itself.
"""

from research.env import configure

configure()

import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402

from research import cli  # noqa: E402
from research.pipeline import point_dir  # noqa: E402
from research.reproduce import point_errors, write_estimation_errors  # noqa: E402
from research.sweep import sweep_configs  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--out", default=None, help="output stem (default: results/<config name>/estimation_error)")
    args, base = cli.parse(p)
    tables, missing = {}, []
    for name, config in sweep_configs(args.config, args.overrides):
        if (point_dir(config) / "eval_done.json").is_file():
            tables[name] = point_errors(config)
        else:
            missing.append(name)
    if not tables:
        sys.exit(f"error: no point of {args.config} has finished its evaluation (none of {', '.join(missing)})")
    command = "python experiments/estimation_error.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    out = pathlib.Path(args.out or f"results/{base.name}/estimation_error")
    out.parent.mkdir(parents=True, exist_ok=True)
    note = f"\nNot evaluated yet: {', '.join(missing)}.\n" if missing else ""
    print(write_estimation_errors(tables, out, out.parent / f"{out.name}_fig", command, note))


if __name__ == "__main__":
    main()

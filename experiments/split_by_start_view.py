"""Table II split by whether each trial started with the tool tip and the slot in both network views.

    python experiments/split_by_start_view.py configs/paper.yaml [key=value ...]

For results made before `eval.start_in_view` existed (the config pins it off): each trial's start is
placed again exactly as it was (same seed stream, same IK), judged in or out of view as the
evaluation now judges a start, and the trials of results/<name>/trials.csv are tabulated separately.
Drawing starts until one is in view gives the old start distribution conditioned on being in view, so
the in-view rows are a fair (smaller) sample of the evaluation with `eval.start_in_view=true`.
Writes results/<name>/table2_in_view.md and .csv. CPU only: ~0.1 s a trial.
"""

from research.env import configure

configure()

import sys  # noqa: E402

from research import cli  # noqa: E402
from research.evaluate import stats  # noqa: E402
from research.evaluate.plant import place_start, start_in_view  # noqa: E402
from research.evaluate.trial import TrialSpec, rejudge  # noqa: E402
from research.reproduce import results_dir  # noqa: E402
from research.sim import world  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    args, config = cli.parse(p)
    if config.eval.start_in_view:
        sys.exit("error: this config draws starts in view already (eval.start_in_view=true): nothing to split")
    out = results_dir(config)
    trials = out / "trials.csv"
    if not trials.exists():
        sys.exit(f"error: {trials} not found: run experiments/reproduce.py {args.config} first")
    rows = rejudge(stats.read_rows([trials]), config.eval)
    scene = world.build(config.scene)
    seen: dict[tuple[int, int], bool] = {}
    for row in rows:
        key = (int(row["screw"]), int(row["seed"]))
        if key not in seen:  # every model ran the same starts
            model, data, _, _ = place_start(scene, config, TrialSpec(*key))
            seen[key] = start_in_view(model, data, key[0], config)
    command = "python experiments/split_by_start_view.py " + " ".join([str(args.config), *args.overrides])
    summary = []
    for label, in_view in (("in view", True), ("out of view", False)):
        part = [r for r in rows if seen[(int(r["screw"]), int(r["seed"]))] == in_view]
        summary += [{"start": label, **s} for s in stats.summarize(part)]
    (out / "table2_in_view.csv").write_text(stats.to_csv(summary))
    (out / "table2_in_view.md").write_text(markdown(summary, command, sum(seen.values()), len(seen)))
    print(out / "table2_in_view.md")


def markdown(summary: list[dict], command: str, in_view: int, starts: int) -> str:
    lines = ["# Table II by trial start: tip and slot in both network views, or not", "",
             f"Made by `{command}` from trials.csv beside it. {in_view} of {starts} starts were in view "
             "(the evaluation now draws only such starts: `eval.start_in_view`).", "",
             stats.table_markdown(summary, before=[("start", lambda s: s["start"])]).rstrip()]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()

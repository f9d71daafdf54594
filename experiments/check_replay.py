"""Does a replayed stopping rule equal running it? Replays, on a recording, the rule another evaluation of the
same trials ran under, and counts the rows that come out identical.

    python experiments/check_replay.py RECORDING_DIR EVAL_DIR

RECORDING_DIR: an evaluation made with `control.converge_threshold=0` (or an `eval/recording/` folder); EVAL_DIR: an
evaluation of the same estimator and seeds under its own rule (read from EVAL_DIR/config.yaml). Prints how many
trial rows agree field for field, and the first differences. Exit status 1 if any row differs.
"""

import argparse
import pathlib
import sys

from research import files
from research.config import load_config
from research.evaluate import stats
from research.evaluate.stopping import StopRule, replay


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("recording", help="evaluation folder of whole trials (trials.csv, trajectories.csv)")
    p.add_argument("evaluation", help="evaluation folder of the same trials under a rule (config.yaml, trials.csv)")
    args = p.parse_args()
    recording, evaluation = pathlib.Path(args.recording), pathlib.Path(args.evaluation)
    try:
        config = load_config(evaluation / "config.yaml")
        c = config.control
        rows, _ = replay(stats.read_rows([recording / "trials.csv"]), files.read_csv(recording / "trajectories.csv"),
                         StopRule(c.converge_threshold, c.converge_ticks, c.converge_on), config.eval)
        ran = stats.read_rows([evaluation / "trials.csv"])
    except FileNotFoundError as err:
        sys.exit(f"error: no file {err.filename}")
    except ValueError as err:
        sys.exit(f"error: {err}")
    same = sum(a == b for a, b in zip(rows, ran))
    print(f"{c.stopping_rule_text()}:\nidentical trial rows: {same} of {len(ran)} ({len(rows)} replayed)")
    for a, b in [(a, b) for a, b in zip(rows, ran) if a != b][:3]:
        print({k: (a[k], b.get(k)) for k in a if a[k] != b.get(k)})
    sys.exit(0 if same == len(ran) == len(rows) else 1)


if __name__ == "__main__":
    main()

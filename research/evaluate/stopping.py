"""Replay other stopping rules on the trials of one evaluation, without running them again.

The servo's stopping rule (`control.converge_threshold`, `control.converge_ticks`) only decides *when* a trial
ends: until the stop, the trial under one rule is the trial under another. So the rows an evaluation would have
written under rule R follow from its trajectories: each trajectory row records the trial's outcome had the servo
stopped on that estimate's arrival (`stop_<field>` for `trial.STOP_FIELDS`, written by `research.evaluate.runner`).
`replay` walks each trial's estimates in order of arrival, applies R (the servo's own test,
`research.control.servo.converged`) to the ones so far and, where it first holds, takes the recorded outcome as the
converged row; a trial where R never fires keeps its own ending (timeout or safety stop). Success is judged by
`trial.engagement`, the one rule.

Which runs can be replayed: a run whose own rule never fires (`control.converge_threshold=0`: every trial runs to
`control.time_limit`) answers every rule. On a run with a rule of its own, a trial that converged before R would
have fired has no record of what came after; `replay` refuses it (`Undetermined`).

The replayed rows equal a run of R when a trial's estimates do not depend on which other trials share its
estimator call: true for a network (a batch padded to a fixed size, each trial's own camera noise), for the oracle
(its noise is keyed by each row's true offset) and for any estimator at `eval.batch=1`.
"""

from __future__ import annotations

from collections import defaultdict, deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from research.control.config import CONVERGE_ON
from research.control.servo import CONVERGED, TIMEOUT, converged
from research.evaluate import stats
from research.evaluate.config import EvalConfig
from research.evaluate.trial import STOP_FIELDS, engagement, succeeded


@dataclass(frozen=True)
class StopRule:
    """Converged once |estimate| < `threshold` (m) for `ticks` consecutive estimates (`on` 'every'), or once the
    per-axis median of the last `ticks` estimates is (`on` 'median'): the servo's rule
    (`research.control.servo.converged`)."""

    threshold: float
    ticks: int
    on: str = "every"

    def __post_init__(self) -> None:
        if not self.threshold > 0:
            raise ValueError(f"a stopping rule's threshold must be > 0 m, got {self.threshold}")
        if self.ticks < 1:
            raise ValueError(f"a stopping rule's ticks must be >= 1, got {self.ticks}")
        if self.on not in CONVERGE_ON:
            raise ValueError(f"a stopping rule is on one of {CONVERGE_ON}, got {self.on!r}")

    @property
    def label(self) -> str:
        return f"{self.threshold * 1e3:g}mm " + (f"x{self.ticks}" if self.on == "every" else f"median{self.ticks}")


class Undetermined(ValueError):
    """A trial converged under its run's own rule before the replayed rule would have stopped it."""


Key = tuple[int, int]  # (screw, seed)


def replay(trials: Sequence[dict], trajectories: Sequence[dict], rule: StopRule, cfg: EvalConfig
           ) -> tuple[list[dict], list[dict]]:
    """The trial rows (in `trials` order) and trajectory rows the evaluation would have written under `rule`.

    `trials` and `trajectories` are one model's rows as `research.evaluate.stats.read_rows` and
    `csv.DictReader` give them back (trajectories with the `stop_*` columns); `cfg` gives the bit and tilt
    limit success is judged with. Raises `Undetermined` naming the trials that cannot be replayed, and
    ValueError for trajectories without the `stop_*` columns."""
    if trajectories and f"stop_{STOP_FIELDS[0]}" not in trajectories[0]:
        raise ValueError("the trajectories have no stop_* columns: they were written before the evaluation "
                         "recorded each estimate's outcome; evaluate again to replay stopping rules")
    by_trial: dict[Key, list[dict]] = defaultdict(list)
    for row in trajectories:
        by_trial[(int(row["screw"]), int(row["seed"]))].append(row)
    rows, undetermined = [], []
    ends: dict[Key, float] = {}  # the replayed stop's time (s) of each trial the rule stops
    for trial in trials:
        key = (int(trial["screw"]), int(trial["seed"]))
        estimates = sorted(by_trial[key], key=lambda r: float(r["time_s"]))
        stop = _first_stop(estimates, trial, rule)
        if stop is None and trial["reason"] == CONVERGED:
            undetermined.append(key)
            continue
        if stop is None:
            rows.append(dict(trial))
            continue
        row = {**trial, **{k: estimates[stop][f"stop_{k}"] for k in STOP_FIELDS}, "reason": CONVERGED}
        engaged, engaged_strict = engagement(row, cfg)
        rows.append({**row, "success": succeeded(CONVERGED, engaged),
                     "success_strict": succeeded(CONVERGED, engaged_strict)})
        ends[key] = float(estimates[stop]["stop_time_s"])
    if undetermined:
        raise Undetermined(f"{len(undetermined)} of {len(trials)} trials (first: M{undetermined[0][0]} seed "
                           f"{undetermined[0][1]}) converged under their run's own stopping rule before {rule.label} "
                           "would have stopped them: replay from an evaluation with control.converge_threshold=0")
    traces = [r for r in trajectories  # in their run's order: those taken before the replayed stops
              if float(r["time_s"]) <= ends.get((int(r["screw"]), int(r["seed"])), float("inf")) + 1e-9]
    return rows, traces


def _first_stop(estimates: Sequence[dict], trial: dict, rule: StopRule) -> int | None:
    """The index in `estimates` of the arrival on which `rule` stops the trial, or None if it never does.

    Only estimates that arrived count (`stop_steps` set). A trial its run stopped for safety took its last arrival
    as that stop (the safety checks come first), so the rule may fire only on the arrivals before it."""
    arrived = [i for i, r in enumerate(estimates) if r["stop_steps"] != ""]
    if trial["reason"] not in (CONVERGED, TIMEOUT):
        arrived = arrived[:-1]
    recent: deque[np.ndarray] = deque(maxlen=rule.ticks)  # the servo's window
    for i in arrived:
        recent.append(np.array([float(estimates[i][f"est_{a}_mm"]) for a in "xyz"]) * 1e-3)
        if converged(recent, rule.threshold, rule.ticks, rule.on):
            return i
    return None


def sweep(trials: Sequence[dict], trajectories: Sequence[dict], rules: Sequence[StopRule], cfg: EvalConfig
          ) -> list[dict]:
    """`stats.summarize`'s rows (per model and screw) of every rule replayed on one or more models' rows, each
    with the rule's `rule` label, `threshold_mm`, `ticks` and `on`; a rule some trial cannot answer
    (`Undetermined`) is left out. Trials and trajectories are matched by model, screw and seed."""
    out = []
    for model in dict.fromkeys(r["model"] for r in trials):
        mine = [r for r in trials if r["model"] == model]
        traces = [r for r in trajectories if r["model"] == model]
        for rule in rules:
            try:
                rows, _ = replay(mine, traces, rule, cfg)
            except Undetermined:
                continue
            out += [{"rule": rule.label, "threshold_mm": rule.threshold * 1e3, "ticks": rule.ticks, "on": rule.on, **s}
                    for s in stats.summarize(rows)]
    return out

"""SR/CE statistics over trial rows, and the paper's Table II as CSV and Markdown.

A row is one trial's dict (see `research.evaluate.trial.TrialResult.row`); the keys used here are
model, screw, success, success_strict, ce_mm, radial_mm.
"""

from __future__ import annotations

import csv
import io
import math
import pathlib
from typing import Iterable, Sequence

import numpy as np

Z95 = 1.959963984540054  # two-sided 95% normal quantile


def wilson_interval(successes: int, trials: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval (lo, hi) of a success proportion, as fractions."""
    if trials <= 0:
        raise ValueError(f"trials must be > 0, got {trials}")
    if not 0 <= successes <= trials:
        raise ValueError(f"successes must be in [0, {trials}], got {successes}")
    p = successes / trials
    denom = 1 + z * z / trials
    center = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    lo = 0.0 if successes == 0 else max(0.0, center - half)  # exact at the ends (rounding leaves ~1e-17)
    hi = 1.0 if successes == trials else min(1.0, center + half)
    return lo, hi


def summarize(rows: Sequence[dict]) -> list[dict]:
    """One summary per (model, screw): n, SR and its 95% Wilson interval, strict SR, CE mean/std (mm)."""
    out = []
    for model, screw in sorted({(r["model"], int(r["screw"])) for r in rows}):
        group = [r for r in rows if r["model"] == model and int(r["screw"]) == screw]
        n = len(group)
        wins = sum(bool(r["success"]) for r in group)
        lo, hi = wilson_interval(wins, n)
        ce = np.array([float(r["ce_mm"]) for r in group])
        out.append({"model": model, "screw": f"M{screw}", "trials": n, "sr": wins / n, "sr_lo": lo, "sr_hi": hi,
                    "sr_strict": sum(bool(r["success_strict"]) for r in group) / n,
                    "ce_mean_mm": float(ce.mean()), "ce_std_mm": float(ce.std(ddof=1)) if n > 1 else 0.0,
                    "converged": sum(r["reason"] == "converged" for r in group) / n})
    return out


def paired_comparison(rows: Sequence[dict], model_a: str, model_b: str) -> list[dict]:
    """Per screw, SR of `model_a` minus `model_b` over the seeds both ran (paired trials), with the exact
    two-sided McNemar p-value from the discordant pairs (a succeeded where b failed, and vice versa)."""
    out = []
    for screw in sorted({int(r["screw"]) for r in rows}):
        a = {r["seed"]: bool(r["success"]) for r in rows if r["model"] == model_a and int(r["screw"]) == screw}
        b = {r["seed"]: bool(r["success"]) for r in rows if r["model"] == model_b and int(r["screw"]) == screw}
        seeds = sorted(a.keys() & b.keys())
        if not seeds:
            continue
        only_a = sum(a[s] and not b[s] for s in seeds)
        only_b = sum(b[s] and not a[s] for s in seeds)
        out.append({"screw": f"M{screw}", "pairs": len(seeds), "sr_diff": (only_a - only_b) / len(seeds),
                    "only_a": only_a, "only_b": only_b, "p_mcnemar": mcnemar_exact(only_a, only_b)})
    return out


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value: discordant pairs binomial(n, 1/2) under equal success rates."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(only_a, only_b) + 1)) / 2**n
    return min(1.0, 2 * tail)


def success_curve(rows: Iterable[dict], tolerances_mm: np.ndarray) -> np.ndarray:
    """SR (fraction) at each radial tolerance: radial lateral offset <= tolerance (mm)."""
    radial = np.array([float(r["radial_mm"]) for r in rows])
    return (radial[None, :] <= np.asarray(tolerances_mm)[:, None]).mean(axis=1)


def read_rows(paths: Iterable[str | pathlib.Path]) -> list[dict]:
    """Trial rows from trials.csv files (several models' files may be concatenated), typed back."""
    rows = []
    for path in paths:
        with pathlib.Path(path).open() as f:
            for row in csv.DictReader(f):
                for key in ("success", "success_strict"):
                    row[key] = row[key] == "True"
                row["screw"] = int(row["screw"])
                rows.append(row)
    return rows


def to_csv(rows: Sequence[dict]) -> str:
    """Rows of dicts (same keys) as CSV text."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0].keys()), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


def table_markdown(summary: Sequence[dict]) -> str:
    """Table II layout: one row per model, per screw 'SR [95% CI]' and 'CE (mm) mean +- std'."""
    screws = sorted({s["screw"] for s in summary}, key=lambda name: -int(name[1:]))  # M8, M6, M4 like the paper
    models = list(dict.fromkeys(s["model"] for s in summary))
    cells = {(s["model"], s["screw"]): s for s in summary}
    head = "| model | " + " | ".join(f"{m} SR [95% CI] | {m} strict SR | {m} CE (mm)" for m in screws) + " |"
    rule = "|---|" + "---|---|---|" * len(screws)
    lines = [head, rule]
    for model in models:
        parts = []
        for screw in screws:
            s = cells.get((model, screw))
            parts += (["", "", ""] if s is None else
                      [f"{100 * s['sr']:.0f}% [{100 * s['sr_lo']:.0f}-{100 * s['sr_hi']:.0f}] (n={s['trials']})",
                       f"{100 * s['sr_strict']:.0f}%", f"{s['ce_mean_mm']:.2f} ± {s['ce_std_mm']:.2f}"])
        lines.append(f"| {model} | " + " | ".join(parts) + " |")
    return "\n".join(lines) + "\n"

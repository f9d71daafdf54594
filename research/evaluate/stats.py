"""SR/CE statistics over trial rows, and the paper's Table II as CSV and Markdown.

A row is one trial's dict (see `research.evaluate.trial.TrialResult.row`); the keys used here are
model, screw, seed, success, success_strict, reason, ce_mm, radial_mm. Success is the protocol's
(`research.evaluate.trial.succeeded`: converged, then the blade engages); a timeout is a failure, counted
in its own column.
"""

from __future__ import annotations

import csv
import io
import math
import pathlib
from typing import Callable, Iterable, Sequence

import numpy as np
from scipy import stats as scipy_stats

from research.control.servo import CONVERGED, PINNED, TIMEOUT
from research.errors import Refusal
from research.evaluate.trial import succeeded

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
    """One summary per (model, screw): trials, successes, SR and its 95% Wilson interval, how the trials ended
    (converged, timeouts, safety stops: counts), strict SR, CE mean/std, median and quartiles over all trials
    (mm; the median is what one safety stop far from the slot leaves standing)."""
    out = []
    for model, screw in sorted({(r["model"], int(r["screw"])) for r in rows}):
        group = [r for r in rows if r["model"] == model and int(r["screw"]) == screw]
        n = len(group)
        wins = sum(bool(r["success"]) for r in group)
        lo, hi = wilson_interval(wins, n)
        ce = np.array([float(r["ce_mm"]) for r in group])
        converged = sum(r["reason"] == CONVERGED for r in group)
        timeouts = sum(r["reason"] == TIMEOUT for r in group)
        out.append({"model": model, "screw": f"M{screw}", "trials": n, "successes": wins, "sr": wins / n,
                    "sr_lo": lo, "sr_hi": hi, "converged": converged, "timeouts": timeouts,
                    "safety_stops": n - converged - timeouts,
                    "sr_strict": sum(bool(r["success_strict"]) for r in group) / n,
                    "ce_mean_mm": float(ce.mean()), "ce_std_mm": float(ce.std(ddof=1)) if n > 1 else 0.0,
                    "ce_median_mm": float(np.median(ce)), "ce_q25_mm": float(np.percentile(ce, 25)),
                    "ce_q75_mm": float(np.percentile(ce, 75))})
    return out


def fisher_exact(wins_a: int, n_a: int, wins_b: int, n_b: int) -> float:
    """Two-sided Fisher exact p-value of equal success rates, wins_a of n_a against wins_b of n_b trials."""
    table = [[wins_a, n_a - wins_a], [wins_b, n_b - wins_b]]
    return float(scipy_stats.fisher_exact(table, alternative="two-sided").pvalue)


def against(summary: Sequence[dict], rows: Sequence[dict], reference: str) -> list[dict]:
    """`summary` rows with a comparison to model `reference` on the same screw: `reference`, `p_fisher` (two-sided
    Fisher exact test of the two SRs), `p_mcnemar` (exact McNemar test over the seeds both ran: the trials are
    paired) and `p_wilcoxon_ce` (Wilcoxon signed-rank test of the paired CEs: where both SRs are near 100% it
    still tells how close the trials ended). Empty for the reference's own rows and where the reference has no
    trials on that screw."""
    ref = {s["screw"]: s for s in summary if s["model"] == reference}
    out = []
    for s in summary:
        r = ref.get(s["screw"]) if s["model"] != reference else None
        if r is None:
            out.append({**s, "reference": "", "p_fisher": "", "p_mcnemar": "", "p_wilcoxon_ce": ""})
            continue
        paired = {c["screw"]: c for c in paired_comparison(rows, reference, s["model"])}.get(s["screw"], {})
        out.append({**s, "reference": reference,
                    "p_fisher": fisher_exact(r["successes"], r["trials"], s["successes"], s["trials"]),
                    "p_mcnemar": paired.get("p_mcnemar", ""), "p_wilcoxon_ce": paired.get("p_wilcoxon_ce", "")})
    return out


def paired_comparison(rows: Sequence[dict], model_a: str, model_b: str) -> list[dict]:
    """Per screw, over the seeds both ran (paired trials): SR of `model_a` minus `model_b` with the exact two-sided
    McNemar p-value from the discordant pairs (a succeeded where b failed, and vice versa), and the median of the
    paired CE differences a - b (mm) with the two-sided Wilcoxon signed-rank p-value."""
    out = []
    for screw in sorted({int(r["screw"]) for r in rows}):
        a = {r["seed"]: r for r in rows if r["model"] == model_a and int(r["screw"]) == screw}
        b = {r["seed"]: r for r in rows if r["model"] == model_b and int(r["screw"]) == screw}
        seeds = sorted(a.keys() & b.keys())
        if not seeds:
            continue
        only_a = sum(bool(a[s]["success"]) and not bool(b[s]["success"]) for s in seeds)
        only_b = sum(bool(b[s]["success"]) and not bool(a[s]["success"]) for s in seeds)
        ce_diff = np.array([float(a[s]["ce_mm"]) - float(b[s]["ce_mm"]) for s in seeds])
        out.append({"screw": f"M{screw}", "pairs": len(seeds), "sr_diff": (only_a - only_b) / len(seeds),
                    "only_a": only_a, "only_b": only_b, "p_mcnemar": mcnemar_exact(only_a, only_b),
                    "ce_median_diff_mm": float(np.median(ce_diff)), "p_wilcoxon_ce": wilcoxon_signed_rank(ce_diff)})
    return out


def mcnemar_exact(only_a: int, only_b: int) -> float:
    """Exact two-sided McNemar p-value: discordant pairs binomial(n, 1/2) under equal success rates."""
    n = only_a + only_b
    if n == 0:
        return 1.0
    tail = sum(math.comb(n, k) for k in range(min(only_a, only_b) + 1)) / 2**n
    return min(1.0, 2 * tail)


def wilcoxon_signed_rank(differences: np.ndarray) -> float:
    """Two-sided Wilcoxon signed-rank p-value that paired differences centre on zero (ties at zero dropped; 1.0
    where every pair ties)."""
    differences = np.asarray(differences, dtype=float)
    if not np.any(differences):
        return 1.0
    return float(scipy_stats.wilcoxon(differences).pvalue)


def success_curve(rows: Iterable[dict], tolerances_mm: np.ndarray) -> np.ndarray:
    """SR (fraction) at each radial tolerance r (mm): the protocol's rule with "the radial lateral offset
    sqrt(along^2 + across^2) <= r" in place of the capture region (a timeout or a safety stop fails at any r)."""
    rows = list(rows)
    radial = np.array([float(r["radial_mm"]) for r in rows])
    converged = np.array([succeeded(r["reason"], True) for r in rows])
    return (converged[None, :] & (radial[None, :] <= np.asarray(tolerances_mm)[:, None])).mean(axis=1)


class TrialsFileError(Refusal, ValueError):
    """A trials.csv that is missing, empty, truncated or not one this project wrote."""


REQUIRED = ("model", "screw", "seed", "success", "success_strict", "reason", "ce_mm", "radial_mm")  # read by the tables
NUMBERS = ("ce_mm", "radial_mm")
# How a trial can end: the servo's reasons (research.control.servo) and the safety stops (research.control.safety).
REASONS = (CONVERGED, TIMEOUT, PINNED, "estimate_nan", "estimate_out_of_range")


def read_rows(paths: Iterable[str | pathlib.Path]) -> list[dict]:
    """Trial rows from trials.csv files (several models' files may be concatenated), typed back (screw an int,
    success and success_strict bools). Read strictly: a missing or empty file, a missing column, an empty or
    malformed field, a truncated row or an unknown `reason` raises `TrialsFileError` naming the file and line,
    so that a damaged file never changes a table silently."""
    rows = []
    for path in map(pathlib.Path, paths):
        if not path.is_file():
            raise TrialsFileError(f"trials file not found: {path}")
        text = path.read_text()
        if text and not text.endswith("\n"):
            raise TrialsFileError(f"{path}, line {text.count(chr(10)) + 1}: the last line is cut short (no line end): "
                                  "the file was not written whole")
        reader = csv.DictReader(io.StringIO(text, newline=""))
        missing = [c for c in REQUIRED if c not in (reader.fieldnames or ())]
        if missing:
            raise TrialsFileError(f"{path}: not a trials file (columns missing: {missing}; header "
                                  f"{reader.fieldnames or 'empty'})")
        before = len(rows)
        for row in reader:
            rows.append(_typed_trial(row, f"{path}, line {reader.line_num}"))
        if len(rows) == before:
            raise TrialsFileError(f"{path}: a header and no trials")
    return rows


def read_labelled_rows(paths: Sequence[str | pathlib.Path], labels: Sequence[str] | None = None) -> list[dict]:
    """`read_rows` of each file in turn, each file's rows renamed to its label in `labels` (one per file, in
    order; None keeps the rows' own `model`): two trainings of one model told apart in a table or a figure."""
    if labels is None:
        return read_rows(paths)
    if len(labels) != len(paths):
        raise TrialsFileError(f"{len(labels)} labels for {len(paths)} trials files: name one label per file")
    return [{**row, "model": label} for path, label in zip(paths, labels) for row in read_rows([path])]


def _typed_trial(row: dict, where: str) -> dict:
    """One trials.csv row with its fields checked and typed back; `where` names the file and line in errors."""
    if None in row or any(value is None for value in row.values()):
        fields = sum(value is not None for key, value in row.items() if key is not None) + len(row.get(None) or ())
        raise TrialsFileError(f"{where}: the row has {fields} fields where the header has "
                              f"{sum(key is not None for key in row)} (truncated or damaged)")
    empty = [c for c in REQUIRED if row[c] == ""]
    if empty:
        raise TrialsFileError(f"{where}: empty fields {empty}")
    for key in ("success", "success_strict"):
        if row[key] not in ("True", "False"):
            raise TrialsFileError(f"{where}: {key} must be True or False, got {row[key]!r}")
        row[key] = row[key] == "True"
    if row["reason"] not in REASONS and not row["reason"].startswith("estimate_shape_"):
        raise TrialsFileError(f"{where}: unknown reason {row['reason']!r} (known: {', '.join(REASONS)})")
    try:
        row["screw"] = int(row["screw"])
        int(row["seed"])
        for key in NUMBERS:
            float(row[key])
    except ValueError as err:
        raise TrialsFileError(f"{where}: {err}") from None
    return row


def to_csv(rows: Sequence[dict]) -> str:
    """Rows of dicts (same keys) as CSV text."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(rows[0].keys()), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buf.getvalue()


Column = tuple[str, Callable[[dict], str]]  # a Markdown column: its header and its cell of one summary row

MEASURED: list[Column] = [
    ("trials", lambda s: str(s["trials"])),
    ("SR [95% CI]", lambda s: f"{100 * s['sr']:.0f}% [{100 * s['sr_lo']:.0f}-{100 * s['sr_hi']:.0f}]"),
    ("converged", lambda s: str(s["converged"])),
    ("timeout", lambda s: str(s["timeouts"])),
    ("safety stop", lambda s: str(s["safety_stops"])),
    ("strict SR", lambda s: f"{100 * s['sr_strict']:.0f}%"),
    ("CE (mm)", lambda s: f"{s['ce_mean_mm']:.2f} ± {s['ce_std_mm']:.2f}"),
    ("CE median (mm)", lambda s: f"{s['ce_median_mm']:.2f}"),
]


def comparison_columns(reference: str) -> list[Column]:
    """The p-value columns of `against(..., reference)` rows ('-' where there is no comparison)."""
    cell = (lambda key: lambda s: "-" if s[key] == "" else f"{s[key]:.2g}")
    return [(f"p vs {reference} (Fisher)", cell("p_fisher")), (f"p vs {reference} (McNemar, paired)", cell("p_mcnemar")),
            (f"p vs {reference} (CE, Wilcoxon paired)", cell("p_wilcoxon_ce"))]


def table_markdown(summary: Sequence[dict], columns: Sequence[Column] = (), before: Sequence[Column] = ()) -> str:
    """Table II, one row per summary row: `before`, model, screw, `MEASURED`, then `columns` (e.g.
    `comparison_columns`, the paper's)."""
    columns = [*before, ("model", lambda s: s["model"]), ("screw", lambda s: s["screw"]), *MEASURED, *columns]
    lines = ["| " + " | ".join(name for name, _ in columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell(s) for _, cell in columns) + " |" for s in summary]
    return "\n".join(lines) + "\n"

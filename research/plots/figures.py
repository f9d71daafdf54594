"""The paper's figures and ours, each drawn from files a job wrote (or, for Fig. 5, from the config).

- `gcw_weights`      Fig. 5: GCW weight vs distance per perception head (the config's Table I values).
- `training_curves`  Fig. 6a/6b: distance loss and close-range (|d| < 16 mm) error per epoch, per model.
- `error_vs_distance` open-loop estimation error vs distance, per model (test split predictions).
- `open_vs_closed_loop` that error beside the error of the estimates the servo acted on, per distance bin.
- `ablation`         SR and CE vs an ablated variable (a sweep's summary rows).
- `error_vs_samples` close-range validation error against training samples seen, per run (online against file).
- `stop_rules`       SR against the stopping rule (threshold, estimates in a row), replayed per model.
"""

from __future__ import annotations

import json
import pathlib
from typing import Sequence

import numpy as np
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator, NullLocator

from research.evaluate.stats import summarize, wilson_interval
from research.files import csv_file, read_csv
from research.model.config import ModelConfig
from research.plots.style import HEAD_COLOURS, MODEL_LABELS, figure, model_colours, quartile_bars, save
from research.train.plateau import plateau


def read_jsonl(path: pathlib.Path) -> list[dict]:
    """Records of a JSON-lines file (one dict per line)."""
    return [json.loads(line) for line in pathlib.Path(path).read_text().splitlines() if line.strip()]


def gcw_weights(model: ModelConfig, path: pathlib.Path, source: str) -> pathlib.Path:
    """Fig. 5: the GCW weight of every head over 0-150 mm, with the bands shaded."""
    import jax.numpy as jnp

    from research.loss import gcw, head_spec

    spec = head_spec(model)
    x = np.linspace(0, 0.15, 601)
    w = np.asarray(gcw(jnp.asarray(x, jnp.float32), spec))
    fig, ax = figure(2.2)
    for h in range(spec.n):
        colour = HEAD_COLOURS[h % len(HEAD_COLOURS)]
        ax.plot(x * 1e3, w[:, h], color=colour, label=f"Head{h + 1} (α={spec.alpha[h]:g})")
        ax.axvspan((spec.mu[h] - spec.sigma[h]) * 1e3, (spec.mu[h] + spec.sigma[h]) * 1e3, color=colour, alpha=0.06)
    ax.set(xlabel="distance |d| (mm)", ylabel="GCW weight", ylim=(0, 1.05), xlim=(0, 150))
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncols=4, fontsize=6, handlelength=1.2)
    return save(fig, path, source)


def training_curves(runs: dict[str, pathlib.Path], path: pathlib.Path, source: str) -> pathlib.Path:
    """Fig. 6: (a) validation distance loss and (b) close-range validation error (mm) per epoch, with the
    error of always predicting zero on the same validation samples (grey dashed; runs from before that
    metric was logged have no such line)."""
    fig, (ax_a, ax_b) = figure(2.0, ncols=2, width=7.16)
    zero_levels = set()
    colours = model_colours(list(runs))
    for name, metrics in runs.items():
        records = [r for r in read_jsonl(metrics) if "val/dist_loss" in r]
        if not records:
            continue
        zero_levels |= {round(r["val/zero_err_mm_close"], 2) for r in records if "val/zero_err_mm_close" in r}
        epoch = [r["epoch"] for r in records]
        colour = colours[name]
        label = MODEL_LABELS.get(name, name)
        ax_a.plot(epoch, [r["train/dist_loss"] for r in records], color=colour, label=f"{label} train")
        ax_a.plot(epoch, [r["val/dist_loss"] for r in records], color=colour, ls="--", label=f"{label} val")
        ax_b.plot(epoch, [r["val/err_mm_close"] for r in records], color=colour, label=label)
    ax_a.set(xlabel="epoch", ylabel="distance loss", yscale="log", title="(a) distance loss")
    ax_b.set(xlabel="epoch", ylabel="error, |d| < 16 mm (mm)", yscale="log", title="(b) close-range error (val)")
    ax_b.axhline(1.0, color="0.5", lw=0.8, ls=":")
    for i, level in enumerate(sorted(zero_levels)):  # one level when every run shares the validation split
        ax_b.axhline(level, color="0.4", lw=1.0, ls="--", label="predict zero" if i == 0 else None)
    for ax in (ax_a, ax_b):
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # epochs are whole numbers
    ax_a.legend()
    ax_b.legend()
    return save(fig, path, source)


def error_vs_samples(runs: dict[str, pathlib.Path], path: pathlib.Path, source: str,
                     rates: dict[str, float] | None = None) -> pathlib.Path:
    """Close-range (|d| < 16 mm) validation error (mm) against training samples seen, one line per run (its
    metrics.jsonl), each marked with the distinct groups it had seen by its last epoch; predicting zero dashed.
    Given `rates` (run -> online samples/s of its recipe alone on the card), a second panel puts each run against
    the GPU minutes its samples take at that rate."""
    panels = 2 if rates else 1
    fig, axes = figure(2.4, width=3.4 * panels, ncols=panels)
    axes = np.atleast_1d(axes)
    zero_levels = set()
    for i, (name, metrics) in enumerate(runs.items()):
        records = [r for r in read_jsonl(metrics) if "val/err_mm_close" in r and "train/samples_seen" in r]
        if not records:
            continue
        zero_levels |= {round(r["val/zero_err_mm_close"], 2) for r in records}
        seen = np.array([r["train/samples_seen"] for r in records], float)
        errors = [r["val/err_mm_close"] for r in records]
        style = dict(color=HEAD_COLOURS[i % len(HEAD_COLOURS)],
                     label=f"{MODEL_LABELS.get(name, name)} ({records[-1]['train/groups_seen']} groups)")
        axes[0].plot(seen / 1e3, errors, **style)
        if rates and name in rates:
            axes[1].plot(seen / rates[name] / 60, errors, **style)
    labels = ["training samples seen (thousands)", "GPU minutes at the recipe's online rate alone"]
    for ax, xlabel in zip(axes, labels):
        ax.axhline(1.0, color="0.5", lw=0.8, ls=":")
        for i, level in enumerate(sorted(zero_levels)):
            ax.axhline(level, color="0.4", lw=1.0, ls="--", label="predict zero" if i == 0 else None)
        ax.set(xlabel=xlabel, ylabel="val error, |d| < 16 mm (mm)", xscale="log", yscale="log")
    axes[0].set_title("close-range validation error against samples seen")
    if rates:
        axes[1].set_title("... against GPU time")
    axes[0].legend(loc="lower left")
    return save(fig, path, source)


def samples_summary(runs: dict[str, pathlib.Path], source: str, rates: dict[str, float] | None = None,
                    trained_otherwise: dict[str, list[str]] | None = None) -> str:
    """Markdown: per run, the close-range validation error (mm) at its last epoch and at its best, the error at
    0 < |d| < 2 mm, the samples and distinct groups it had seen by then, beside predicting zero's error on the same
    samples, the plateau rule's reading (research.train.plateau), and given `rates` (online samples/s alone) the
    GPU minutes those samples take. `trained_otherwise` (run -> 'key run's value -> config's value' entries) is
    listed under the table: the runs that were trained otherwise than their point's config says now."""
    lines = ["# Close-range validation error against training samples seen (|d| < 16 mm)", "",
             f"Made by `{source}` from each run's metrics.jsonl.", "",
             "| run | epochs | samples seen | distinct groups seen | val err_mm_close, last (best, epoch) | "
             "val err_mm_near (0-2 mm), last | val err_mm, last | train err_mm_close, last | val: predicting zero | "
             "last quarter: drop (plateau < 5%) | samples/s in training | online samples/s alone | GPU minutes |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, metrics in runs.items():
        r = [x for x in read_jsonl(metrics) if "val/err_mm_close" in x and "train/samples_seen" in x]
        if not r:
            continue
        last, best = r[-1], min(r, key=lambda x: x["val/err_mm_close"])
        rate = np.median([x["samples_per_s"] for x in r[1:]] or [r[0]["samples_per_s"]])
        near = f"{last['val/err_mm_near']:.2f}" if "val/err_mm_near" in last else "not logged"
        reading = (plateau([x["train/samples_seen"] for x in r], [x["val/err_mm_close"] for x in r])
                   if len(r) > 1 else None)
        verdict = "-" if reading is None else f"{reading.drop:.0%} ({'plateaued' if reading.plateaued else 'falling'})"
        alone = (f"{rates[name]:.0f} | {last['train/samples_seen'] / rates[name] / 60:.1f}" if rates and name in rates
                 else "- | -")
        lines.append(f"| {name} | {last['epoch']} | {last['train/samples_seen']} | {last['train/groups_seen']} | "
                     f"{last['val/err_mm_close']:.2f} ({best['val/err_mm_close']:.2f}, {best['epoch']}) | {near} | "
                     f"{last['val/err_mm']:.2f} | {last['train/err_mm_close']:.2f} | {last['val/zero_err_mm_close']:.2f} | "
                     f"{verdict} | {rate:.0f} | {alone} |")
    otherwise = {name: entries for name, entries in (trained_otherwise or {}).items() if entries}
    if otherwise:
        lines += ["", "Trained otherwise than the point's config (run's value -> config's value):", ""]
        lines += [f"- {name}: {', '.join(entries)}" for name, entries in otherwise.items()]
    return "\n".join(lines) + "\n"


def training_summary(runs: dict[str, pathlib.Path], source: str) -> str:
    """Markdown: per model, the epochs where close-range errors first fall below 1 mm, the best validation
    close-range error beside the error of predicting zero there, and the last epoch."""
    lines = ["# Training summary (close range: |d| < 16 mm)", "", f"Made by `{source}` from each run's metrics.jsonl.", "",
             "| model | epochs | train err_mm_close first < 1 mm | val err_mm_close best (epoch) | val: predicting zero | "
             "last epoch: train / val err_mm_close | last epoch: train / val err_mm | samples/s |",
             "|---|---|---|---|---|---|---|---|"]
    for name, metrics in runs.items():
        r = [x for x in read_jsonl(metrics) if "val/err_mm_close" in x]
        if not r:
            continue
        below = next((x["epoch"] for x in r if x["train/err_mm_close"] < 1.0), "never")
        best = min(r, key=lambda x: x["val/err_mm_close"])
        last = r[-1]
        rate = np.median([x["samples_per_s"] for x in r[1:]] or [r[0]["samples_per_s"]])
        zero = f"{last['val/zero_err_mm_close']:.2f}" if "val/zero_err_mm_close" in last else "not logged"
        lines.append(f"| {name} | {last['epoch']} | {below} | {best['val/err_mm_close']:.2f} ({best['epoch']}) | {zero} | "
                     f"{last['train/err_mm_close']:.2f} / {last['val/err_mm_close']:.2f} | "
                     f"{last['train/err_mm']:.2f} / {last['val/err_mm']:.2f} | {rate:.0f} |")
    return "\n".join(lines) + "\n"


def error_vs_distance(predictions: Sequence[pathlib.Path], path: pathlib.Path, source: str) -> pathlib.Path:
    """Median (line) and interquartile range (band) of the estimation error in 8 mm distance bins."""
    fig, ax = figure(2.3)
    bins = np.arange(0, 160, 8.0)
    tables = [read_csv(file) for file in predictions]
    colours = model_colours([rows[0]["model"] for rows in tables])
    for rows in tables:
        name = rows[0]["model"]
        d = np.array([float(r["distance_mm"]) for r in rows])
        e = np.array([float(r["error_mm"]) for r in rows])
        idx = np.digitize(d, bins) - 1
        centre, med, lo, hi = [], [], [], []
        for b in range(len(bins) - 1):
            sel = e[idx == b]
            if len(sel):
                centre.append(bins[b] + 4)
                q = np.percentile(sel, [25, 50, 75])
                lo.append(q[0]), med.append(q[1]), hi.append(q[2])
        colour = colours[name]
        ax.plot(centre, med, color=colour, label=MODEL_LABELS.get(name, name), marker=".")
        ax.fill_between(centre, lo, hi, color=colour, alpha=0.15, lw=0)
    ax.set(xlabel="true distance |d| (mm)", ylabel="estimation error (mm)", yscale="log")
    ax.legend()
    return save(fig, path, source)


def pool_seeds(rows: list[dict], offline: dict[str, dict], trials: dict[str, list[dict]],
               groups: dict[str, list[str]]) -> tuple[list[dict], list[str], dict[str, dict], list[dict]]:
    """`ablation`'s rows, points, offline errors and seed rows with each group of seeds (`research.sweep.seed_groups`:
    group name -> its points) as one entry: its pooled trials' statistics (`trials`: point -> its trial rows), the
    mean of its seeds' offline errors, and each seed's own rows of `rows` (named by the group, with its own offline
    errors as `offline_<key>`)."""
    if all(len(names) == 1 for names in groups.values()):
        return rows, list(groups), offline, []
    pooled = [{"point": group, **r} for group, names in groups.items()
              for r in summarize([t for name in names for t in trials[name]])]
    seeds = [{**r, **{f"offline_{k}": v for k, v in offline.get(r["point"], {}).items()}, "point": group}
             for group, names in groups.items() if len(names) > 1 for r in rows if r["point"] in names]
    mean = {group: {key: sum(offline[n][key] for n in names) / len(names) for key in offline[names[0]]}
            for group, names in groups.items() if all(n in offline for n in names)}
    return pooled, list(groups), mean, seeds


def ablation(rows: Sequence[dict], points: Sequence[str], title: str, path: pathlib.Path, source: str,
             offline: dict[str, dict] | None = None, seed_rows: Sequence[dict] = ()) -> pathlib.Path:
    """SR (with 95% interval) and CE (median and quartiles) per screw for each point of an ablation sweep, and,
    where `offline` gives them (point -> the evaluation's offline errors), the test-split estimation error.

    `rows` are sweep summary rows (point, screw, sr, sr_lo, sr_hi, ce_median_mm, ce_q25_mm, ce_q75_mm:
    `research.evaluate.stats.summarize`'s); `points` gives
    the x axis (categorical, in sweep order); `offline[point]` has error_mm, error_close_mm and
    zero_predictor_close_mm (|d| < 16 mm; the error of always predicting zero). Where a point pools several
    seeds (`research.sweep.seed_groups`), `rows` hold the pooled trials' statistics and `seed_rows` each seed's own
    rows under the pooled point's name (with their `offline_*` errors), drawn as hollow markers beside it in every
    panel (their spread: the seeds' error bar).
    """
    fig, axes = figure(2.2, ncols=3 if offline else 2, width=7.16)
    ax_sr, ax_ce = axes[0], axes[1]
    screws = sorted({r["screw"] for r in rows}, key=lambda s: -int(str(s).lstrip("M")))
    x = np.arange(len(points))
    for i, screw in enumerate(screws):
        cell = {r["point"]: r for r in rows if r["screw"] == screw}
        sel = [cell.get(p) for p in points]
        shift = (i - (len(screws) - 1) / 2) * 0.08
        xs = np.array([xi + shift for xi, r in zip(x, sel) if r is not None])
        sel = [r for r in sel if r is not None]
        colour = HEAD_COLOURS[i]
        sr = np.array([float(r["sr"]) for r in sel]) * 100
        err = np.array([[float(r["sr"]) - float(r["sr_lo"]), float(r["sr_hi"]) - float(r["sr"])] for r in sel]).T * 100
        ax_sr.errorbar(xs, sr, yerr=err, color=colour, marker="o", ls="none", capsize=2, label=str(screw))
        ax_ce.errorbar(xs, [float(r["ce_median_mm"]) for r in sel], yerr=quartile_bars(sel),
                       color=colour, marker="o", ls="none", capsize=2, label=str(screw))
        seeds = [r for r in seed_rows if r["screw"] == screw]
        if seeds:
            xs = [points.index(r["point"]) + shift + 0.04 for r in seeds]
            for ax, key in ((ax_sr, "sr"), (ax_ce, "ce_median_mm")):
                scale = 100 if key == "sr" else 1
                ax.plot(xs, [float(r[key]) * scale for r in seeds], ls="none", marker="o", ms=3, mfc="none",
                        color=colour, label="each seed" if i == 0 and ax is ax_sr else None)
    pooled = ", seeds pooled" if seed_rows else ""
    fig.suptitle(title, fontsize=8)
    ax_sr.set(ylabel="success rate (%)", ylim=(0, 105), title=f"(a) SR, 95% interval{pooled}")
    ax_ce.set(ylabel="convergence error, median (mm)", title="(b) CE, quartiles")
    ax_ce.set_ylim(bottom=0)
    ax_sr.legend()
    if offline:
        ax_off = axes[2]
        have = [(xi, offline[p]) for xi, p in zip(x, points) if p in offline]
        xs = [xi for xi, _ in have]
        ax_off.plot(xs, [o["error_close_mm"] for _, o in have], "o", color=HEAD_COLOURS[0], label="|d| < 16 mm")
        ax_off.plot(xs, [o["zero_predictor_close_mm"] for _, o in have], "_", ms=14, color="grey",
                    label="predict zero, |d| < 16 mm")
        ax_off.plot(xs, [o["error_mm"] for _, o in have], "s", color=HEAD_COLOURS[3], label="all")
        seeds = [r for r in seed_rows if r["screw"] == screws[0] and "offline_error_mm" in r]  # one row a seed
        for key, marker, colour in (("offline_error_close_mm", "o", HEAD_COLOURS[0]),
                                    ("offline_error_mm", "s", HEAD_COLOURS[3])):
            ax_off.plot([points.index(r["point"]) + 0.12 for r in seeds], [r[key] for r in seeds], ls="none",
                        marker=marker, ms=3, mfc="none", color=colour)
        values = [v for _, o in have for v in (o["error_close_mm"], o["zero_predictor_close_mm"], o["error_mm"])
                  if np.isfinite(v) and v > 0]
        ax_off.set(ylabel="test estimation error (mm)", yscale="log",
                   title="(c) open loop, " + ("seed mean and each" if seed_rows else "test split"))
        if values:
            ax_off.set_ylim(min(values) / 4, max(values) * 1.5)  # room below the points for the legend
        ax_off.legend(fontsize="x-small", loc="lower center")
    for ax in axes:  # the same categorical axis in every panel, whichever points a panel has values for
        ax.set_xticks(x, points, rotation=20, ha="right")
        ax.set_xlim(-0.5, len(points) - 0.5)
    return save(fig, path, source)


def servo_trajectories(files: Sequence[pathlib.Path], path: pathlib.Path, source: str, per_screw: int = 2) -> pathlib.Path:
    """True (solid) and estimated (dotted) |offset| vs time of the first trials of each screw, per model."""
    rows = [r for f in files if csv_file(f).exists() for r in read_csv(f)]
    screws = sorted({int(r["screw"]) for r in rows}, reverse=True)
    fig, axes = figure(2.2, width=7.16, ncols=max(len(screws), 1))
    axes = np.atleast_1d(axes)
    colours = model_colours([r["model"] for r in rows])
    for ax, screw in zip(axes, screws):
        for model in colours:
            trials = [r for r in rows if r["model"] == model and int(r["screw"]) == screw]
            for seed in sorted({int(r["seed"]) for r in trials})[:per_screw]:
                sel = [r for r in trials if int(r["seed"]) == seed]
                t = [float(r["time_s"]) for r in sel]
                true = [np.linalg.norm([float(r[f"true_{a}_mm"]) for a in "xyz"]) for r in sel]
                est = [np.linalg.norm([float(r[f"est_{a}_mm"]) for a in "xyz"]) for r in sel]
                colour = colours[model]
                ax.plot(t, true, color=colour, label=MODEL_LABELS.get(model, model) if seed == min(
                    int(r["seed"]) for r in trials) else None)
                ax.plot(t, est, color=colour, ls=":", lw=0.8)
        ax.set(xlabel="time (s)", ylabel="|offset| (mm)", yscale="log", title=f"M{screw}")
    handles, _ = axes[0].get_legend_handles_labels()
    axes[0].legend(handles=[*handles, Line2D([], [], color="0.3", label="true"),
                            Line2D([], [], color="0.3", ls=":", lw=0.8, label="estimated")])
    return save(fig, path, source)


def open_vs_closed_loop(tables: dict, path: pathlib.Path, source: str) -> pathlib.Path:
    """Median estimation error per true-distance bin, per model: (a) open loop (solid, test split) against
    closed loop (dashed, every 10 Hz estimate of the trials); (b) the closed-loop estimates split by where the
    tip was: above the slot's plane (solid, where the data lies) or below it (dotted). `tables`: model name ->
    `research.evaluate.estimation_error.ModelErrors`."""
    from research.evaluate.estimation_error import ordered_labels

    labels = ordered_labels([b for m in tables.values() for b in [*m.open_loop, *m.closed_loop, *m.below]])
    x = {label: i for i, label in enumerate(labels)}
    fig, axes = figure(2.4, width=7.16, ncols=2)
    colours = model_colours(list(tables))
    panels = ((axes[0], (("open_loop", "-", "open loop"), ("closed_loop", "--", "closed loop")), "(a) open vs closed loop"),
              (axes[1], (("above", "-", "tip above plane"), ("below", ":", "tip below plane")), "(b) closed loop, by tip height"))
    for ax, series, title in panels:
        for model, m in tables.items():
            colour = colours[model]
            for field, style, what in series:
                bins = getattr(m, field)
                ax.plot([x[b.label] for b in bins], [b.median_mm for b in bins], ls=style, marker=".", color=colour,
                        label=f"{MODEL_LABELS.get(model, model)}, {what}")
        ax.set_xticks(range(len(labels)), labels, rotation=20, ha="right")
        ax.set(xlabel="true distance |d| (mm)", ylabel="median estimation error (mm)", yscale="log", title=title)
        ax.legend(fontsize="x-small", ncols=2)
    return save(fig, path, source)


def stop_rules(rows: Sequence[dict], path: pathlib.Path, source: str) -> pathlib.Path:
    """SR (trials of all screws pooled, 95% Wilson interval) against the stopping rule's threshold, one line per
    rule kind and count (each of the last N estimates below it: solid; their median: dashed), one panel per model;
    from `research.evaluate.stopping.sweep`'s rows."""
    models = list(dict.fromkeys(r["model"] for r in rows))
    kinds = sorted({(r["on"], int(r["ticks"])) for r in rows}, key=lambda k: (k[0] != "every", k[1]))
    ticks = sorted({int(r["ticks"]) for r in rows})
    fig, axes = figure(2.3, ncols=len(models), width=min(7.16, 2.4 * len(models)))
    for ax, model in zip(np.atleast_1d(axes), models):
        for k, (on, tick) in enumerate(kinds):
            cells: dict[float, list[int]] = {}
            for r in rows:
                if r["model"] == model and (r["on"], int(r["ticks"])) == (on, tick):
                    wins, n = cells.get(float(r["threshold_mm"]), [0, 0])
                    cells[float(r["threshold_mm"])] = [wins + int(r["successes"]), n + int(r["trials"])]
            if not cells:
                continue
            x = sorted(cells)
            sr = np.array([cells[t][0] / cells[t][1] for t in x])
            lo, hi = np.array([wilson_interval(*cells[t]) for t in x]).T
            ax.errorbar(np.array(x) * (1 + 0.02 * (k - (len(kinds) - 1) / 2)), sr * 100,
                        yerr=[(sr - lo) * 100, (hi - sr) * 100], marker="o", ms=3, capsize=2,
                        ls="-" if on == "every" else "--", color=HEAD_COLOURS[ticks.index(tick) % len(HEAD_COLOURS)],
                        label=f"{tick} in a row" if on == "every" else f"median of {tick}")
        ax.set(xscale="log", xlabel="stop threshold (mm)", ylim=(0, 105),
               title=MODEL_LABELS.get(model, model.replace("oracle_noise", "oracle, noise ")))
        ax.set_xticks(sorted({float(r["threshold_mm"]) for r in rows}))
        ax.xaxis.set_major_formatter("{x:g}")
        ax.xaxis.set_minor_locator(NullLocator())
    np.atleast_1d(axes)[0].set_ylabel("success rate, all screws (%)")
    np.atleast_1d(axes)[0].legend(fontsize="xx-small", ncols=2 if len(kinds) > 4 else 1)
    return save(fig, path, source)

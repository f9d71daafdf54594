"""The robustness suite: every model's closed-loop trials under each condition's levels, beside the nominal ones.

    suite = read_suite(path)                      # {condition: [level values]} of a robustness config
    rows = run_suite(models, conditions.levels(suite))
    summary = summarize(rows)                     # per model, condition and level: SR (Wilson), CE, McNemar vs nominal
    text = markdown(summary, rows, models, command)

A `Model` is a label, the config its trials run under (the one it was trained and evaluated with) and its
estimator (a run directory's network, or the oracle). A level's trials are `runner.run_trials` with the level's
overrides applied to that config and its world transform (`research.evaluate.conditions`); nothing else of the
evaluation changes (the success rule of `trial.succeeded`: converged and engaged, a timeout fails). The seeds are
the nominal ones, so a level's trial k and the nominal trial k share their world (paired: McNemar's test).

Each level's rows are kept in `<work_dir>/<level key>-<hash>/trials.csv`, the hash over the level's config, its
transform and the estimator (the network's best checkpoint files): a suite that was stopped goes on from the first
level it had not finished (from that level's finished lockstep batches, in partial/), and a retrained network or
another config never reuses old rows.
"""

from __future__ import annotations

import hashlib
import pathlib
import shutil
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Sequence

from omegaconf import DictConfig, OmegaConf

from research.config import Config, ConfigError, replace, to_yaml
from research.control.config import STOPPING_RULE
from research.evaluate import stats
from research.evaluate.conditions import CONDITIONS, NOMINAL, Level
from research.evaluate.runner import estimator_factory, model_label, run_trials, trial_workers
from research.evaluate.trial import rejudge, trial_specs

SUITE_KEY = "robustness"  # the key of a config file that holds the suite (`research.config` leaves it out)


def read_suite(path: str | pathlib.Path) -> dict[str, list]:
    """The `robustness:` mapping of a config file: condition name -> list of level values."""
    raw = OmegaConf.load(pathlib.Path(path))
    suite = raw.get(SUITE_KEY) if isinstance(raw, DictConfig) else None
    if not isinstance(suite, DictConfig) or not suite:
        raise ConfigError(f"config file {path} has no '{SUITE_KEY}:' mapping of conditions to lists of levels")
    return OmegaConf.to_container(suite)


@dataclass(frozen=True)
class Model:
    """One estimator of the suite: its label in the tables, the config its trials run under, and its network's
    run directory (None for the oracle, `eval.estimator=oracle`)."""

    label: str
    config: Config
    run_dir: pathlib.Path | None = None

    def work_dir(self) -> pathlib.Path:
        """Where the level rows are kept: the network's run directory, or the config's for the oracle."""
        return (self.run_dir or pathlib.Path(self.config.run_root) / self.config.name) / "robustness"

    def fingerprint(self) -> str:
        """The estimator's identity: the oracle's noise, or the bytes of the network's best checkpoint."""
        if self.run_dir is None or self.config.eval.estimator == "oracle":
            return model_label(self.config)
        digest = hashlib.sha1()
        best = self.run_dir / "checkpoints" / "best"
        for file in sorted(p for p in best.rglob("*") if p.is_file()):
            digest.update(str(file.relative_to(best)).encode())
            digest.update(file.read_bytes())
        return digest.hexdigest()


def level_config(model: Model, level: Level) -> Config:
    """The config of `model`'s trials under `level` (its overrides applied)."""
    return replace(model.config, list(level.overrides))


def run_level(model: Model, level: Level, log=print, pool: ProcessPoolExecutor | None = None) -> list[dict]:
    """`model`'s trial rows under `level` (each with `condition` and `level` first), run (in `pool`'s processes,
    `runner.trial_workers`, if given) or read back."""
    config = level_config(model, level)
    factory = estimator_factory(config, model.run_dir)  # checks the network before any trial
    key = hashlib.sha1("\n".join([to_yaml(config), repr(level.transform), model.label, model.fingerprint()])
                       .encode()).hexdigest()[:10]
    folder = model.work_dir() / f"{level.key}-{key}"
    done = folder / "trials.csv"
    if done.exists():
        log(f"[robustness] {model.label} {level.condition} {level.label}: rows of {done}")
        rows = rejudge(stats.read_rows([done]), config.eval)
    else:
        log(f"[robustness] {model.label} {level.condition} {level.label}: "
            f"{config.eval.trials} trials x {len(config.scene.screws)} screws")
        specs = trial_specs(config.eval, list(config.scene.screws))
        start = time.perf_counter()
        trials, _ = run_trials(config, factory, model.label, specs, folder / "partial", level.transform, pool)
        log(f"[robustness] {model.label} {level.condition} {level.label}: {len(trials)} trials in "
            f"{time.perf_counter() - start:.0f} s")
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "config.yaml").write_text(to_yaml(config))
        (folder / "level.txt").write_text(f"{level.condition}: {level.label}\noverrides: {list(level.overrides)}\n"
                                          f"transform: {level.transform!r}\n")
        done.with_suffix(".tmp").write_text(stats.to_csv(trials))
        done.with_suffix(".tmp").replace(done)  # never a half-written file
        shutil.rmtree(folder / "partial", ignore_errors=True)
        rows = trials
    return [{"condition": level.condition, "level": level.label, **r} for r in rows]


def run_suite(models: Sequence[Model], levels: Sequence[Level], log=print, earlier: Sequence[dict] = ()) -> list[dict]:
    """Every model's rows under every level (`levels` starts with the nominal one), model by model, each model's
    levels in one set of worker processes that keep its network. A level whose rows `earlier` (an earlier suite's
    <name>_trials.csv, `stats.read_rows`) holds for the model is taken from it, if its nominal rows of the model
    are this run's (`earlier_levels`)."""
    if not levels or levels[0] != NOMINAL:
        raise ValueError("the levels of a suite start with the nominal one (conditions.levels)")
    for model in models:  # every network checked (checkpoint, image size) before any trial
        estimator_factory(model.config, model.run_dir)
    rows = []
    for model in models:
        with trial_workers(model.config) as pool:
            rows += model_rows(model, levels, log, earlier, pool)
    return rows


def model_rows(model: Model, levels: Sequence[Level], log, earlier: Sequence[dict],
               pool: ProcessPoolExecutor | None) -> list[dict]:
    """One model's rows of `run_suite`, its levels run in `pool`."""
    nominal = run_level(model, levels[0], log, pool)
    reused = earlier_levels(earlier, model.label, nominal)
    rows = list(nominal)
    for level in levels[1:]:
        if (level.condition, level.label) in reused:
            log(f"[robustness] {model.label} {level.condition} {level.label}: rows of the earlier trials")
            kept = rejudge([{k: v for k, v in r.items() if k not in ("condition", "level")}
                            for r in reused[level.condition, level.label]], level_config(model, level).eval)
            rows += [{"condition": level.condition, "level": level.label, **r} for r in kept]
        else:
            rows += run_level(model, level, log, pool)
    return rows


def earlier_levels(earlier: Sequence[dict], label: str, nominal: Sequence[dict]) -> dict[tuple[str, str], list[dict]]:
    """The rows an earlier suite's trials hold for model `label`, by (condition, level label), if its nominal
    rows of that model are `nominal` to the last digit written (the same network in the same worlds: a suite
    whose run directory was lost goes on from its committed trials); else none."""
    mine = [r for r in earlier if r["model"] == label]
    if not nominal or _as_text([r for r in mine if r["condition"] == NOMINAL.condition]) != _as_text(nominal):
        return {}
    reused: dict[tuple[str, str], list[dict]] = {}
    for r in mine:
        if r["condition"] != NOMINAL.condition:
            reused.setdefault((r["condition"], r["level"]), []).append(r)
    return reused


def _as_text(rows: Sequence[dict]) -> str:
    """Trial rows as the CSV text a report's trials file holds them ('' for none)."""
    return stats.to_csv([{k: str(v) for k, v in r.items()} for r in rows]) if rows else ""


def summarize(rows: Sequence[dict]) -> list[dict]:
    """Per (model, condition, level), in the rows' order, pooled over the screws: `stats.summarize`'s columns;
    `p_mcnemar`, the exact McNemar p-value against the model's nominal trials of the same screws and seeds
    (empty for the nominal rows and where no seed is shared, e.g. an untrained screw size); and `p_vs_first`,
    the same test against the first model's trials of this level, seed by seed (empty for the first model)."""
    groups = list(dict.fromkeys((r["model"], r["condition"], r["level"]) for r in rows))
    first_model = groups[0][0] if groups else ""
    out = []
    for model, condition, level in groups:
        mine = [r for r in rows if (r["model"], r["condition"], r["level"]) == (model, condition, level)]
        pooled = stats.summarize([{**r, "screw": 0} for r in mine])[0]
        nominal = [r for r in rows if r["model"] == model and r["condition"] == NOMINAL.condition]
        first = [r for r in rows if (r["model"], r["condition"], r["level"]) == (first_model, condition, level)]
        screws = "/".join(f"M{s}" for s in sorted({int(r["screw"]) for r in mine}))
        out.append({"model": model, "condition": condition, "level": level, "screws": screws,
                    **{k: v for k, v in pooled.items() if k not in ("model", "screw")},
                    "p_mcnemar": "" if condition == NOMINAL.condition else _paired_p(mine, nominal),
                    "p_vs_first": "" if model == first_model else _paired_p(mine, first)})
    return out


def _paired_p(rows: Sequence[dict], others: Sequence[dict]) -> float | str:
    """The exact McNemar p-value of `rows`' successes against those of `others` with the same (screw, seed);
    '' where none is shared."""
    theirs = {(int(r["screw"]), int(r["seed"])): bool(r["success"]) for r in others}
    pairs = [(bool(r["success"]), theirs[(int(r["screw"]), int(r["seed"]))]) for r in rows
             if (int(r["screw"]), int(r["seed"])) in theirs]
    if not pairs:
        return ""
    return stats.mcnemar_exact(sum(a and not b for a, b in pairs), sum(b and not a for a, b in pairs))


def stopping_rule(models: Sequence[Model]) -> str:
    """The success rule the models' trials share, in words; `ConfigError` naming the key if they differ (the
    suite compares the models under one rule)."""
    for key in STOPPING_RULE:
        values = {m.label: getattr(m.config.control, key) for m in models}
        if len(set(values.values())) > 1:
            raise ConfigError(f"config key 'control.{key}' differs between the models ({values}): the suite compares "
                              "them under one stopping rule")
    return (f"the servo converged and the blade then engages the slot; a timeout or a safety stop fails. Converged: "
            f"{models[0].config.control.stopping_rule_text()}")


def _sr(s: dict) -> str:
    return f"{100 * s['sr']:.0f}% [{100 * s['sr_lo']:.0f}-{100 * s['sr_hi']:.0f}]"


def markdown(summary: Sequence[dict], rows: Sequence[dict], command: str, rule: str) -> str:
    """The suite's report: what each condition changes, SR and CE per condition and level for every model
    (pooled over screws) beside the nominal, then every (level, model, screw) row in Table II's columns."""
    models = list(dict.fromkeys(s["model"] for s in summary))
    conditions = list(dict.fromkeys(s["condition"] for s in summary if s["condition"] != NOMINAL.condition))
    lines = [f"# Robustness: {', '.join(models)}", "", f"Made by `{command}`.", "",
             f"Success: {rule}. SR with its 95% Wilson interval over all trials of the level (the screws pooled); "
             "CE = mean |tip - slot centre| where the trial ended, mm; p = exact McNemar test against the same "
             "model's nominal trials of the same seeds (paired)"
             + ("; p vs: the same test of a model against the first at the same level, seed by seed" if len(models) > 1
                else "") + ". Each condition acts only on the closed-loop "
             "trials; 'training saw' gives the default config's ranges (a network trained otherwise, e.g. "
             "configs/paper_light.yaml, has its own in its run's config.yaml).", "", "## Conditions", "",
             "| condition | what a level changes | training saw |", "|---|---|---|"]
    lines += [f"| {name} | {CONDITIONS[name].about} | {CONDITIONS[name].training} |" for name in conditions]
    versus = [f"{m} p vs {models[0]}" for m in models[1:]]  # each later model against the first, seed by seed
    head = "| condition | level | screws | trials | " + " | ".join(
        [f"{m} SR [95% CI] | {m} CE (mm) | {m} p" for m in models] + versus) + " |"
    lines += ["", "## SR and CE per condition and level", "", head,
              "|" + "---|" * (4 + 3 * len(models) + len(versus))]
    by_key = {(s["model"], s["condition"], s["level"]): s for s in summary}
    for condition, level in dict.fromkeys((s["condition"], s["level"]) for s in summary):
        first = next(s for s in summary if (s["condition"], s["level"]) == (condition, level))
        cells = []
        for m in models:
            s = by_key.get((m, condition, level))
            cells += ["-"] * 3 if s is None else [_sr(s), f"{s['ce_mean_mm']:.2f} ± {s['ce_std_mm']:.2f}",
                                                  "-" if s["p_mcnemar"] == "" else f"{s['p_mcnemar']:.2g}"]
        for m in models[1:]:
            s = by_key.get((m, condition, level))
            cells.append("-" if s is None or s["p_vs_first"] == "" else f"{s['p_vs_first']:.2g}")
        lines.append(f"| {condition} | {level} | {first['screws']} | {first['trials']} | " + " | ".join(cells) + " |")
    per_screw = []
    for condition, level in dict.fromkeys((r["condition"], r["level"]) for r in rows):
        per_screw += [{**s, "condition": condition, "level": level} for s in stats.summarize(
            [r for r in rows if (r["condition"], r["level"]) == (condition, level)])]
    lines += ["", "## Per screw", "", stats.table_markdown(
        per_screw, before=[("condition", lambda s: s["condition"]), ("level", lambda s: s["level"])])]
    return "\n".join(lines)

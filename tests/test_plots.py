"""Figure style: what a reader sees on the axes."""

import numpy as np

from research.evaluate.stats import summarize
from research.plots.style import PALETTE, figure, model_colours, plain_log_ticks


def _tick_labels(axis) -> list[str]:
    labels = [t.get_text() for t in axis.get_majorticklabels() + axis.get_minorticklabels()]
    return [text for text in labels if text]


def test_log_axes_are_labelled_in_plain_numbers():
    fig, ax = figure()
    ax.plot(np.geomspace(40, 700, 5), np.geomspace(5.4, 0.87, 5))
    ax.set(xscale="log", yscale="log")
    plain_log_ticks(fig)
    fig.canvas.draw()
    x, y = _tick_labels(ax.xaxis), _tick_labels(ax.yaxis)
    assert {"50", "100", "200", "300", "500"} <= set(x) and {"1", "2", "3", "5"} <= set(y)
    assert not any("10^" in t or "times" in t or "$" in t for t in x + y)
    assert "40" not in x and "70" not in x  # only 2, 3 and 5 times a power of ten between the decades


def test_a_wide_log_axis_labels_its_decades_alone():
    fig, ax = figure()
    ax.plot([0.01, 1000], [1, 2])
    ax.set(xscale="log")
    plain_log_ticks(fig)
    fig.canvas.draw()
    assert set(_tick_labels(ax.xaxis)) <= {"0.001", "0.01", "0.1", "1", "10", "100", "1000", "10000"}


def test_two_seeds_of_a_setting_are_drawn_as_one_entry_over_their_pooled_trials(tmp_path):
    from research.plots import figures

    def trials(successes: int) -> list[dict]:
        return [{"model": "det_mph", "screw": 8, "seed": s, "success": s < successes, "success_strict": False,
                 "reason": "converged", "ce_mm": 0.5 + s, "radial_mm": 0.1, "ik_worst_um": 1.0} for s in range(10)]

    per_point = {"a": trials(2), "a_s1": trials(6), "b": trials(9)}
    rows = [{"point": name, **r} for name, t in per_point.items() for r in summarize(t)]
    offline = {name: {"error_mm": e, "error_close_mm": e / 2, "zero_predictor_close_mm": 6.0}
               for name, e in (("a", 4.0), ("a_s1", 2.0), ("b", 3.0))}
    shown, points, mean, seeds = figures.pool_seeds(rows, offline, per_point, {"a": ["a", "a_s1"], "b": ["b"]})
    assert points == ["a", "b"] and [(r["point"], r["trials"], r["sr"]) for r in shown] == [("a", 20, 0.4),
                                                                                            ("b", 10, 0.9)]
    assert [(r["point"], r["sr"]) for r in seeds] == [("a", 0.2), ("a", 0.6)]  # each seed, under its group
    assert [r["offline_error_mm"] for r in seeds] == [4.0, 2.0]  # with its own open-loop error
    assert mean["a"]["error_mm"] == 3.0 and mean["b"] == offline["b"]
    png = figures.ablation(shown, points, "seeds", tmp_path / "seeds", "test", mean, seeds)
    assert png.exists() and png.with_suffix(".pdf").exists()
    assert figures.pool_seeds(rows, offline, per_point, {n: [n] for n in per_point}) == (rows, list(per_point),
                                                                                          offline, [])


def test_every_model_of_a_figure_gets_its_own_colour():
    """Two trainings of one network under their own labels are told apart, and the named networks keep theirs."""
    colours = model_colours(["fovea192_nobench", "det_mph", "fovea192", "det_sph", "fovea192"])
    assert list(colours) == ["fovea192_nobench", "det_mph", "fovea192", "det_sph"]
    assert colours["det_mph"] == PALETTE["det_mph"] and colours["det_sph"] == PALETTE["det_sph"]
    assert len(set(colours.values())) == 4
    many = model_colours([f"run{i}" for i in range(8)])  # more labels than colours: reused, never missing
    assert len(many) == 8 and len(set(many.values())) == 6

"""Figure style: what a reader sees on the axes."""

import numpy as np

from research.plots.style import figure, plain_log_ticks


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

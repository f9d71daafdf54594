"""Open- against closed-loop estimation error: the binning and the convergence rows, on rows a reader can check."""

import numpy as np

from research.evaluate import estimation_error as ee


def _trace(screw: int, seed: int, t: float, est: tuple, true: tuple) -> dict:
    row = {"model": "m", "screw": str(screw), "seed": str(seed), "time_s": str(t)}
    row.update({f"est_{a}_mm": str(v) for a, v in zip("xyz", est)})
    row.update({f"true_{a}_mm": str(v) for a, v in zip("xyz", true)})
    return row


def test_closed_loop_error_is_the_distance_between_estimate_and_truth():
    rows = [_trace(4, 1, 0.0, (3, 0, 4), (0, 0, 0)), _trace(4, 1, 0.1, (1, 1, 1), (1, 1, 4))]
    distance, error = ee.closed_loop(rows)
    np.testing.assert_allclose(distance, [0.0, np.sqrt(18)])
    np.testing.assert_allclose(error, [5.0, 3.0])


def test_benchmarks_get_their_own_bin_and_bins_are_half_open():
    distance = np.array([0.0, 0.0, 1.0, 2.0, 3.0, 200.0])
    error = np.array([0.1, 0.3, 1.0, 2.0, 4.0, 9.0])
    bins = {b.label: b for b in ee.binned(distance, error, benchmark_bin=True)}
    assert list(bins) == ["benchmark", "0-2", "2-4", "128+"]
    assert bins["benchmark"].n == 2 and np.isclose(bins["benchmark"].median_mm, 0.2)
    assert bins["0-2"].n == 1 and bins["2-4"].n == 2 and np.isclose(bins["2-4"].median_mm, 3.0)
    merged = {b.label: b for b in ee.binned(distance, error, benchmark_bin=False)}
    assert "benchmark" not in merged and merged["0-2"].n == 3


def test_at_convergence_reads_the_last_estimate_of_converged_trials_only():
    traces = [_trace(4, 1, 0.0, (9, 0, 0), (20, 0, 0)), _trace(4, 1, 0.2, (0.3, 0, 0), (2, 0, 0)),
              _trace(4, 1, 0.1, (5, 0, 0), (8, 0, 0)), _trace(6, 2, 0.5, (0, 0, 0), (30, 0, 0))]
    trials = [{"screw": "4", "seed": "1", "reason": "converged"}, {"screw": "6", "seed": "2", "reason": "timeout"}]
    final = ee.at_convergence(traces, trials)
    assert final["trials"] == 1
    assert np.isclose(final["estimate_mm"], 0.3) and np.isclose(final["true_mm"], 2.0)
    assert np.isclose(final["error_mm"], 1.7)


def test_below_plane_sorts_tips_into_head_plate_and_beside_and_counts_unconverged_trials_in_the_plate():
    """M6: head radius 5 mm, head height k 3.9 mm below the slot centre."""
    traces = [_trace(6, 1, 0.0, (0, 0, 0), (1, 0, -1)),      # over the head, below its top
              _trace(6, 1, 0.1, (0, 0, 0), (8, 0, -2)),      # beside the head, above the plate
              _trace(6, 1, 0.2, (0, 0, 0), (8, 0, -5)),      # inside the plate
              _trace(6, 1, 0.3, (0, 0, 0), (0, 0, 3))]       # above the plane
    trials = [{"screw": "6", "seed": "1", "reason": "timeout", "height_mm": "-5.0"},
              {"screw": "6", "seed": "2", "reason": "timeout", "height_mm": "-1.0"},
              {"screw": "6", "seed": "3", "reason": "converged", "height_mm": "-9.0"}]
    where = ee.below_plane(traces, trials)
    assert (where.over_head, where.beside_head, where.in_plate) == (0.25, 0.25, 0.25)
    assert (where.unconverged, where.unconverged_in_plate) == (2, 1)


def test_near_the_slot_a_shrunk_estimate_and_a_sideways_one_are_told_apart():
    true = np.array([[0.6, 0.0, 0.0], [0.0, 1.2, 0.0], [0.0, 0.0, 3.0], [0.0, 0.0, 0.0]])  # mm; the last on the slot
    shrunk = ee.near_slot(0.3 * true, true)
    assert [b.label for b in shrunk] == ["0.5-1", "1-1.5", "2-4"]  # empty bins and the zero offset left out
    assert all(b.n == 1 and np.isclose(b.gain_along, 0.3) and np.isclose(b.cosine, 1.0) for b in shrunk)
    sideways = ee.near_slot(np.roll(true, 1, axis=1), true)  # the same length, at right angles
    assert all(np.isclose(b.gain_along, 0.0) and np.isclose(b.cosine, 0.0) for b in sideways)

"""Evaluation: engagement geometry, statistics, and closed-loop oracle trials on the simulated humanoid."""

import csv
import math
import sys
import types

import numpy as np
import pytest

from research.config import load_config, to_yaml
from research.control.servo import CONVERGED, STOPPED, TIMEOUT, ServoLog
from research.evaluate import stats
from research.evaluate.engagement import Bit, LateralOffset, engages, lateral_offset
from research.evaluate.estimators import Estimate, NetworkEstimator, OracleEstimator, head_columns
from research.evaluate.runner import evaluate, run_trials, estimator_factory
from research.evaluate.trial import STOP_FIELDS, TrialSpec, bit_for, judge, rejudge, trial_specs

M6 = Bit(slot_width=1.6e-3, head_diameter=10e-3, blade_thickness=1.28e-3, blade_width=8e-3)


def test_lateral_offset_splits_along_and_across_the_slot():
    slot_dir = np.array([np.cos(0.3), np.sin(0.3), 0.0])
    across = np.array([-np.sin(0.3), np.cos(0.3), 0.0])
    tip = 0.001 * slot_dir + 0.0004 * across + np.array([0, 0, 0.002])
    tool = np.array([np.sin(0.05), 0, -np.cos(0.05)])  # pointing down, tilted 0.05 rad
    off = lateral_offset(tip, np.zeros(3), slot_dir, np.array([0, 0, 1.0]), tool)
    np.testing.assert_allclose([off.along, off.perpendicular, off.height, off.tilt], [0.001, 0.0004, 0.002, 0.05],
                               atol=1e-12)


@pytest.mark.parametrize("perp, along, tilt, tolerant, strict", [
    (0.0, 0.0, 0.0, True, True),
    (0.15e-3, 0.0, 0.0, True, True),  # strict bound (n - b)/2 = 0.16 mm
    (0.5e-3, 0.0, 0.0, True, False),
    (1.44e-3, 0.0, 0.0, True, False),  # tolerant bound (n + b)/2 = 1.44 mm
    (1.50e-3, 0.0, 0.0, False, False),
    (0.0, 2.2e-3, 0.0, True, True),  # along bound (dk - W)/2 + b = 2.28 mm
    (0.0, 2.4e-3, 0.0, False, False),
    (0.0, 0.0, 0.08, False, False),  # too tilted
])
def test_engagement_bounds(perp, along, tilt, tolerant, strict):
    off = LateralOffset(along=along, perpendicular=perp, height=0.0, tilt=tilt)
    assert engages(off, M6, max_tilt=0.07) is tolerant
    assert engages(off, M6, max_tilt=0.07, strict=True) is strict


def test_bits_follow_iso_1207():
    cfg = load_config().eval
    bit = bit_for(4, cfg)
    assert bit.slot_width == pytest.approx(1.2e-3) and bit.head_diameter == pytest.approx(7e-3)
    assert bit.perpendicular_bound == pytest.approx(0.5 * 1.2e-3 * 1.8)


def test_wilson_interval_known_values():
    lo, hi = stats.wilson_interval(93, 100)
    assert lo == pytest.approx(0.8625, abs=1e-3) and hi == pytest.approx(0.9657, abs=1e-3)
    assert stats.wilson_interval(100, 100)[1] == 1.0 and stats.wilson_interval(0, 10)[0] == 0.0
    assert stats.wilson_interval(0, 3)[0] == 0.0 and stats.wilson_interval(3, 3)[1] == 1.0  # no rounding residue
    with pytest.raises(ValueError, match="successes"):
        stats.wilson_interval(11, 10)


def test_a_trial_succeeds_only_if_the_servo_converged_and_the_blade_engages():
    bit, on_slot, beside = bit_for(6, load_config().eval), LateralOffset(0.0, 0.0, 0.0, 0.0), LateralOffset(0, 0.003, 0, 0)
    judged = {(status, reason, name): judge("m", TrialSpec(6, 1), offset, 0.0, 0.05, ServoLog(status, reason), 1.0,
                                            bit, 0.07)
              for status, reason in ((CONVERGED, ""), (STOPPED, TIMEOUT), (STOPPED, "estimate_nan"))
              for name, offset in (("on", on_slot), ("beside", beside))}
    assert {key: (r.success, r.success_strict, r.reason) for key, r in judged.items()} == {
        (CONVERGED, "", "on"): (True, True, "converged"), (CONVERGED, "", "beside"): (False, False, "converged"),
        (STOPPED, TIMEOUT, "on"): (False, False, "timeout"), (STOPPED, TIMEOUT, "beside"): (False, False, "timeout"),
        (STOPPED, "estimate_nan", "on"): (False, False, "estimate_nan"),
        (STOPPED, "estimate_nan", "beside"): (False, False, "estimate_nan")}


def test_rejudging_rows_fails_timeouts_and_checks_the_bit():
    """Rows judged by the old rule (a timeout was pushed down where it stopped) are judged again from their
    geometry: the timeout that engaged fails, the converged rows keep their outcome; a converged row whose
    recorded success disagrees with the config's bit is refused."""
    cfg = load_config().eval
    row = {"model": "m", "screw": 6, "seed": "1", "along_mm": "0.1", "perpendicular_mm": "0.2", "height_mm": "0.0",
           "tilt_deg": "1.0"}
    rows = [{**row, "reason": "converged", "success": True, "success_strict": False},
            {**row, "reason": "converged", "success": False, "success_strict": False, "perpendicular_mm": "2.0"},
            {**row, "reason": "timeout", "success": True, "success_strict": False}]
    assert [(r["success"], r["success_strict"]) for r in rejudge(rows, cfg)] == [(True, False), (False, False),
                                                                                 (False, False)]
    with pytest.raises(ValueError, match="eval.blade_thickness_ratio"):
        rejudge(rows, load_config(overrides=["eval.blade_thickness_ratio=0.1"]).eval)


def summary_rows():
    """det_mph: 8 of 10 on M4, a baseline: 2 of 10 (same seeds); one timeout and one safety stop each."""
    ends = ["converged"] * 8 + ["timeout", "estimate_nan"]
    return [{"model": m, "screw": 4, "seed": k, "success": k < wins, "success_strict": k < 1, "reason": ends[k],
             "ce_mm": 1.0 + k / 10, "radial_mm": k / 10} for m, wins in (("det_mph", 8), ("base", 2)) for k in range(10)]


def test_one_far_safety_stop_moves_the_ce_mean_but_not_its_median():
    rows = summary_rows()[:10]
    rows[-1] = {**rows[-1], "ce_mm": 160.0}  # the safety stop ended 160 mm away
    s = stats.summarize(rows)[0]
    assert s["ce_mean_mm"] == pytest.approx((sum(1.0 + k / 10 for k in range(9)) + 160.0) / 10)
    assert s["ce_median_mm"] == pytest.approx(1.45)


def test_fisher_exact_against_a_hand_computed_case():
    """8/10 against 2/10: the tables as or less likely than the observed one under the hypergeometric null
    (margins 10/10/10/10) are k = 0, 1, 2, 8, 9, 10 successes of the first row: C(10,k) C(10,10-k) / C(20,10)."""
    hand = sum(math.comb(10, k) * math.comb(10, 10 - k) for k in (0, 1, 2, 8, 9, 10)) / math.comb(20, 10)
    assert hand == pytest.approx(4252 / 184756)
    assert stats.fisher_exact(8, 10, 2, 10) == pytest.approx(hand, rel=1e-9)
    assert stats.fisher_exact(5, 10, 5, 10) == pytest.approx(1.0)
    ref, base = sorted(stats.against(stats.summarize(summary_rows()), summary_rows(), "det_mph"),
                       key=lambda s: s["model"] != "det_mph")
    assert ref["p_fisher"] == ref["p_mcnemar"] == "" and ref["reference"] == ""
    assert base["reference"] == "det_mph" and base["p_fisher"] == pytest.approx(hand)
    assert base["p_mcnemar"] == pytest.approx(stats.mcnemar_exact(6, 0))


def test_table_columns_and_curve():
    summary = stats.against(stats.summarize(summary_rows()), summary_rows(), "det_mph")
    ref = next(s for s in summary if s["model"] == "det_mph")
    assert (ref["trials"], ref["successes"], ref["sr"], ref["converged"], ref["timeouts"], ref["safety_stops"],
            ref["sr_strict"]) == (10, 8, 0.8, 8, 1, 1, 0.1)
    table = stats.table_markdown(summary, stats.comparison_columns("det_mph")).splitlines()
    assert [c.strip() for c in table[0].strip("|").split("|")] == [
        "model", "screw", "trials", "SR [95% CI]", "converged", "timeout", "safety stop", "strict SR", "CE (mm)",
        "CE median (mm)", "p vs det_mph (Fisher)", "p vs det_mph (McNemar, paired)",
        "p vs det_mph (CE, Wilcoxon paired)"]
    assert table[2].startswith("| base | M4 | 10 | 20% [") and "| 8 | 1 | 1 | 10% |" in table[2]
    assert table[3].endswith("| - | - | - |")  # the reference is not tested against itself
    # SR at a radial tolerance: the converged trials within it (the timeout at 0.8 mm counts at no tolerance)
    np.testing.assert_allclose(stats.success_curve(summary_rows()[:10], np.array([0.0, 0.35, 0.75, 1.0])),
                               [0.1, 0.4, 0.8, 0.8])


def test_the_paper_tolerance_is_read_from_its_table():
    from research import paper
    from scipy.stats import norm

    assert paper.implied_tolerance_mm("det_mph", "M4") == pytest.approx(0.8 + 0.5 * norm.ppf(0.93))
    assert paper.implied_tolerance_mm("det_mph", "M8") is None and paper.implied_tolerance_mm("oracle", "M4") is None


def test_network_estimator_reports_every_head(monkeypatch):
    class FakePredictor:
        @staticmethod
        def load(run_dir):
            assert run_dir == "runs/x"
            return FakePredictor()

        def predict_full(self, head, torso, angles, fovea=None):
            heads = np.array([[[0.01, 0, 0], [0.002, 0, 0]]] * len(head), np.float32)
            return {"offset": heads[:, 1], "offset_heads": heads, "head": np.ones(len(head), np.int32),
                    "confidence": np.array([[0.3, 0.7]] * len(head), np.float32)}

    monkeypatch.setitem(sys.modules, "research.train.predictor", types.SimpleNamespace(Predictor=FakePredictor))
    est = NetworkEstimator("runs/x")(np.zeros((2, 4, 4, 3), np.uint8), np.zeros((2, 4, 4, 3), np.uint8),
                                     np.zeros((2, 2)), None)
    assert est.offset.shape == (2, 3) and est.offset.dtype == np.float64
    assert head_columns(est.trial(1)) == pytest.approx({
        "chosen_head": 2, "confidence_h1": 0.3, "confidence_h2": 0.7, "offset_h1_x_mm": 10.0, "offset_h1_y_mm": 0.0,
        "offset_h1_z_mm": 0.0, "offset_h2_x_mm": 2.0, "offset_h2_y_mm": 0.0, "offset_h2_z_mm": 0.0})
    assert head_columns(Estimate(np.zeros(3))) == {"chosen_head": ""}  # the oracle has no heads
    with pytest.raises(ValueError, match="offset_heads"):
        Estimate(np.zeros((2, 3)), np.zeros(2), np.zeros((2, 2)), np.zeros((2, 3, 3))).check(2)


def test_oracle_noise_has_its_size_and_seed_and_answers_each_row_alone():
    truth = np.random.default_rng(0).uniform(-0.05, 0.05, (20000, 3))
    oracle = OracleEstimator(noise=0.001, seed=3)
    noise = oracle(None, None, None, truth).offset - truth
    assert abs(noise.std() - 0.001) < 3e-5 and abs(np.corrcoef(noise[:-1, 0], noise[1:, 0])[0, 1]) < 0.03
    np.testing.assert_array_equal(noise + truth, OracleEstimator(noise=0.001, seed=3)(None, None, None, truth).offset)
    assert not np.array_equal(noise + truth, OracleEstimator(noise=0.001, seed=4)(None, None, None, truth).offset)
    alone = np.stack([oracle(None, None, None, truth[[k]]).offset[0] for k in (7, 3)])
    np.testing.assert_array_equal(alone, oracle(None, None, None, truth[[7, 3]]).offset)  # any batch, any order
    np.testing.assert_array_equal(OracleEstimator()(None, None, None, truth + 1).offset, truth + 1)


def oracle_config(noise=0.0, trials=2, **extra):
    overrides = [f"eval.trials={trials}", "eval.workers=1", "eval.gif_trials=0", "eval.estimator=oracle",
                 f"eval.oracle_noise={noise}"] + [f"{k}={v}" for k, v in extra.items()]
    return load_config(overrides=overrides)


def test_oracle_servo_succeeds_on_every_screw_with_sub_0_3_mm_error():
    config = oracle_config(trials=2)
    rows, traces = run_trials(config, estimator_factory(config, None), "oracle", trial_specs(config.eval, [4, 6, 8]))
    assert len(rows) == 6
    for r in rows:
        assert r["reason"] == "converged", r
        assert r["success"] and r["ce_mm"] < 0.3, r
        assert 15 <= r["start_mm"] <= 115  # placed 30-100 mm away, then the arm sags under gravity
        trace = [t for t in traces if (t["screw"], t["seed"]) == (r["screw"], r["seed"])]
        assert len(trace) == r["estimates"]  # one trajectory row per 10 Hz estimate
        first, last = (np.linalg.norm([t[f"true_{a}_mm"] for a in "xyz"]) for t in (trace[0], trace[-1]))
        assert last < 1.0 < first  # the trajectory runs from the start to the slot
        assert trace[0]["est_x_mm"] == pytest.approx(trace[0]["true_x_mm"])  # the oracle sees the truth


class PushingOracle:
    """The truth, but 4 mm too high: the servo keeps pushing the tip 4 mm down towards the screw."""

    uses_images = False

    def __init__(self, worker: int) -> None:
        pass

    def __call__(self, head, torso, head_angles, true_offset, fovea=None):
        return Estimate(np.asarray(true_offset) + [0.0, 0.0, 0.004])


@pytest.mark.parametrize("contacts", [True, False])
def test_the_tool_rests_on_the_screw_instead_of_passing_into_it(contacts):
    """With eval.tool_contacts the bit stops on the head top or in the slot (at most its depth t below the
    top) or, if it slid off the head, on the plate (the head height k below the top); without, the push
    carries it into the solid head."""
    from research.sim.world import ISO1207

    config = load_config(overrides=["eval.trials=2", "eval.workers=1", "eval.gif_trials=0", "control.time_limit=4",
                                    f"eval.tool_contacts={str(contacts).lower()}"])
    rows, _ = run_trials(config, PushingOracle, "pushing", trial_specs(config.eval, [4, 8]))
    for r in rows:
        iso = ISO1207[r["screw"]]
        over_head = np.hypot(r["along_mm"], r["perpendicular_mm"]) < iso.dk / 2 * 1e3
        floor_mm = -(iso.t if over_head else iso.k) * 1e3
        if contacts:
            assert r["height_mm"] > floor_mm - 0.3, r
        else:
            assert r["height_mm"] < floor_mm - 0.1, r  # inside the head (or the plate)


def _starts_in_view(config, seeds, screw=6):
    from research.evaluate.plant import place_start, start_in_view
    from research.evaluate.trial import TrialSpec
    from research.sim import world

    scene = world.build(config.scene)
    return [start_in_view(*place_start(scene, config, TrialSpec(screw, seed))[:2], screw, config) for seed in seeds]


def test_trials_start_with_tip_and_slot_in_both_views_unless_told_otherwise():
    seeds = range(1_000_000, 1_000_012)
    assert all(_starts_in_view(oracle_config(), seeds))
    assert not all(_starts_in_view(oracle_config(**{"eval.start_in_view": "false"}), seeds))


def test_oracle_noise_grows_the_error_as_expected():
    """Per axis the command low-passes the estimate noise (std s): each 10 Hz tick moves it a share
    k = 1 - exp(-gain / 10 Hz) of the way, so its std is s sqrt(k / (2 - k)) ~ 0.27 s, and the 3D
    error about sqrt(3) 0.27 s ~ 0.47 s (the servo never 'converges' and runs to the time limit)."""
    noise = 0.002
    config = oracle_config(noise=noise, trials=2, **{"control.time_limit": 6.0})
    rows, _ = run_trials(config, estimator_factory(config, None), "noisy", trial_specs(config.eval, [6, 8]))
    ce = np.mean([r["ce_mm"] for r in rows]) / 1e3
    k = 1 - np.exp(-config.control.gain / config.control.estimator_hz)
    expected = np.sqrt(3 * k / (2 - k)) * noise
    assert 0.3 * expected < ce < 2.5 * expected, (ce, expected)
    assert all(r["reason"] == "timeout" for r in rows)


def test_evaluate_writes_rows_trajectories_and_table_but_no_figure(tmp_path):
    config = oracle_config(trials=1, **{"scene.screws": "[6]"})
    result = evaluate(config, None, tmp_path)
    assert result["trials"] == 1 and result["summary"][0]["sr"] == 1.0
    header = (tmp_path / "trials.csv").read_text().splitlines()[0].split(",")
    for key in ("model", "screw", "seed", "success", "success_strict", "ce_mm", "perpendicular_mm", "along_mm",
                "steps", "time_s", "reason"):
        assert key in header
    with open(tmp_path / "trajectories.csv", newline="") as f:
        trajectory = list(csv.DictReader(f))
    assert {t["chosen_head"] for t in trajectory} == {""}  # the oracle has no heads
    trial = next(csv.DictReader(open(tmp_path / "trials.csv")))
    assert {k: trajectory[-1][f"stop_{k}"] for k in STOP_FIELDS} == {k: trial[k] for k in STOP_FIELDS}  # it stopped
    assert "| oracle | M6 | 1 | 100% [" in (tmp_path / "table.md").read_text()
    assert not list(tmp_path.glob("*.png"))  # figures are the jobs' and plots', from these files
    assert not (tmp_path / "partial").exists()  # the per-batch rows go once the whole run is written


def test_finished_lockstep_batches_leave_their_rows_behind(tmp_path):
    """A run stopped early keeps the trials its workers finished: partial/trials_worker<w>.csv and
    trajectories_worker<w>.csv, rewritten after every lockstep batch (here 2 batches of 1 trial), with the rows
    the run returns."""
    config = oracle_config(trials=2, **{"scene.screws": "[8]", "eval.batch": 1})
    rows, traces = run_trials(config, estimator_factory(config, None), "oracle", trial_specs(config.eval, [8]),
                              tmp_path / "partial")
    partial = stats.read_rows([tmp_path / "partial" / "trials_worker0.csv"])
    assert [(r["screw"], int(r["seed"]), float(r["ce_mm"])) for r in partial] == \
        [(r["screw"], r["seed"], pytest.approx(r["ce_mm"])) for r in rows]
    with open(tmp_path / "partial" / "trajectories_worker0.csv", newline="") as f:
        assert [float(t["est_x_mm"]) for t in csv.DictReader(f)] == [pytest.approx(t["est_x_mm"]) for t in traces]
    assert not list((tmp_path / "partial").glob("*.tmp"))


class ImageCheckingOracle:
    """Uses images: checks what the loop hands a network, then answers with the truth."""

    uses_images = True
    calls: list = []

    def __init__(self, worker: int) -> None:
        pass

    def __call__(self, head, torso, head_angles, true_offset, fovea=None):
        self.calls.append((head.shape, torso.shape, head.dtype, head_angles.dtype, len(true_offset)))
        return Estimate(np.asarray(true_offset))


def test_the_loop_hands_an_image_estimator_batched_views(tmp_path):
    from research.sim import cameras

    config = load_config(overrides=["eval.trials=2", "eval.workers=1", "eval.gif_trials=0", "scene.screws=[8]",
                                    "scene.image_scale=0.1"])
    rows, _ = run_trials(config, ImageCheckingOracle, "checker", trial_specs(config.eval, [8]))
    width, height = cameras.crop_size(0.1)
    head, torso, dtype, angle_dtype, batch = ImageCheckingOracle.calls[0]
    assert head == torso == (2, height, width, 3) and dtype == np.uint8 and angle_dtype == np.float32 and batch == 2
    assert all(r["success"] for r in rows)


class NaNEstimator:
    uses_images = False

    def __init__(self, worker: int) -> None:
        pass

    def __call__(self, head, torso, head_angles, true_offset, fovea=None):
        return Estimate(np.full((len(true_offset), 3), np.nan))


def test_a_nan_estimate_stops_the_trial_and_fails_it():
    config = load_config(overrides=["eval.trials=1", "eval.workers=1", "scene.screws=[6]"])
    (row,), _ = run_trials(config, NaNEstimator, "nan", trial_specs(config.eval, [6]))
    assert row["reason"] == "estimate_nan" and not row["success"]
    assert row["time_s"] < 0.2 and abs(row["ce_mm"] - row["start_mm"]) < 1.0  # stopped where it started


def test_paired_comparison_counts_discordant_seeds():
    rows = [{"model": m, "screw": 4, "seed": k, "success": ok, "ce_mm": 1.0}
            for k in range(10) for m, ok in (("a", True), ("b", k < 2))]
    (cmp,) = stats.paired_comparison(rows, "a", "b")
    assert cmp["pairs"] == 10 and cmp["only_a"] == 8 and cmp["only_b"] == 0 and cmp["sr_diff"] == 0.8
    assert cmp["p_mcnemar"] == pytest.approx(2 / 2**8)
    assert stats.mcnemar_exact(3, 3) == 1.0
    assert cmp["ce_median_diff_mm"] == 0.0 and cmp["p_wilcoxon_ce"] == 1.0  # every pair ties


def test_paired_ce_test_sees_a_shift_the_srs_cannot():
    """Both models succeed on every seed (McNemar p 1), but a ends 0.1-0.3 mm closer on all 12 seeds: the
    signed-rank test's exact two-sided p is 2 / 2^12 (all ranks on one side); on a mixed case, where a is
    closer on 6 seeds and farther by as much on 6, it is 1."""
    rows = [{"model": m, "screw": 6, "seed": k, "success": True, "ce_mm": 0.8 + (0 if m == "a" else 0.1 + 0.2 * k / 11)}
            for k in range(12) for m in ("a", "b")]
    (cmp,) = stats.paired_comparison(rows, "a", "b")
    assert cmp["p_mcnemar"] == 1.0 and cmp["ce_median_diff_mm"] == pytest.approx(-0.2)
    assert cmp["p_wilcoxon_ce"] == pytest.approx(2 / 2**12)
    mixed = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6]) * np.array([[1], [-1]])
    assert stats.wilcoxon_signed_rank(mixed.ravel()) == pytest.approx(1.0)


def test_a_stopped_evaluation_goes_on_from_its_finished_batches(tmp_path):
    """An evaluation into a folder whose partial/ holds finished batches of the same config takes those trials
    from the files (here one of two batches, its CE marked) and runs only the rest; the rows then equal an
    uninterrupted run's. Batches of another config are discarded."""
    config = oracle_config(noise=0.001, trials=2, **{"scene.screws": "[8]", "eval.batch": 1, "control.time_limit": 4})
    evaluate(config, None, tmp_path / "whole")
    out = tmp_path / "stopped"
    specs = trial_specs(config.eval, [8])
    run_trials(config, estimator_factory(config, None), "oracle_noise1mm", specs[:1], out / "partial")
    ce = stats.read_rows([out / "partial" / "trials_worker0.csv"])[0]["ce_mm"]
    marked = (out / "partial" / "trials_worker0.csv").read_text().replace(ce, "123.0")
    (out / "partial" / "trials_worker0.csv").write_text(marked)
    (out / "config.yaml").write_text(to_yaml(config))
    evaluate(config, None, out)
    resumed, whole = (stats.read_rows([d / "trials.csv"]) for d in (out, tmp_path / "whole"))
    assert resumed[0]["ce_mm"] == "123.0" and resumed[1] == whole[1]  # the first taken from its file, not re-run
    assert (out / "trajectories.csv").read_text() == (tmp_path / "whole" / "trajectories.csv").read_text()
    assert not (out / "partial").exists()
    run_trials(config, estimator_factory(config, None), "oracle_noise1mm", specs[:1], out / "partial")
    (out / "partial" / "trials_worker0.csv").write_text(marked)
    other = oracle_config(noise=0.001, trials=2, **{"scene.screws": "[8]", "eval.batch": 1, "control.time_limit": 5})
    evaluate(other, None, out)  # another config: the marked batch is not taken
    assert "123.0" not in (out / "trials.csv").read_text()

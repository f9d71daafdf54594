"""The measurement-group plan's rules: the same numbers on numpy and jax arrays, and the candidate rounds'
bookkeeping (which candidate a point keeps, in which order the samples come)."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from research.config import load_config
from research.data import plan as rules
from research.data.plan import Plan
from research.sim import cameras


def _mujoco_rotation(rotvec: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(rotvec)
    quat, mat = np.zeros(4), np.zeros(9)
    mujoco.mju_axisAngle2Quat(quat, rotvec / angle, angle)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


def test_rotations_agree_with_mujoco_on_numpy_and_jax():
    rng = np.random.default_rng(0)
    for rotvec in rng.normal(0, 0.5, (5, 3)):
        np.testing.assert_allclose(rules.rotation_matrix(rotvec), _mujoco_rotation(rotvec), atol=1e-14)
        np.testing.assert_allclose(jax.jit(rules.rotation_matrix)(jnp.asarray(rotvec, jnp.float32)),
                                   _mujoco_rotation(rotvec), atol=1e-6)
    np.testing.assert_allclose(rules.rotation_matrix(np.zeros(3)), np.eye(3), atol=0)
    a, b = (v / np.linalg.norm(v) for v in rng.normal(size=(2, 3)))
    turn = rules.minimal_rotation(a, b)
    np.testing.assert_allclose(turn @ a, b, atol=1e-12)
    np.testing.assert_allclose(turn @ np.cross(a, b), np.cross(a, b), atol=1e-12)  # about their common normal
    np.testing.assert_allclose(jax.jit(rules.minimal_rotation)(jnp.asarray(a), jnp.asarray(b)), turn, atol=1e-6)


def test_in_view_is_the_same_test_on_numpy_and_jax():
    """A camera at the origin looking along -z: the centre is in view, a point behind it or beyond the margin is
    not; jitted jax gives the same answers."""
    k = cameras.crop_intrinsics("head", 0.25)
    pos, mat = np.zeros(3), np.eye(3)
    edge = (0.5 - 0.02) * k.width / k.fx  # x/depth of a point 2% of the width inside the right border
    cases = {"centre": ([[0, 0, -1.0]], True), "behind": ([[0, 0, 1.0]], False),
             "inside the margin": ([[0.0, 0, -1], [edge, 0, -1]], False),
             "two in view": ([[0.0, 0, -1], [0.5 * edge, 0, -1]], True)}
    in_view = jax.jit(lambda p: cameras.in_view(k, jnp.zeros(3), jnp.eye(3), p, 0.04))
    for name, (points, expected) in cases.items():
        points = np.array(points)
        assert bool(cameras.in_view(k, pos, mat, points, 0.04)) is expected, name
        assert bool(in_view(jnp.asarray(points, jnp.float32))) is expected, name


def test_candidate_rounds_keep_each_points_first_accepted_candidate():
    """Round k tries candidate k of the points still pending; a point keeps the first candidate accepted; a point
    no candidate places, or one the group does not have, has no handle."""
    accept = {(0, 0): 0, (0, 1): 2, (1, 0): 1}  # (group, point) -> the round whose candidate is accepted
    tried = []

    def attempt(pending, rows):
        k = int(rows[0] - 1 - pending[0, 1] * rules.CANDIDATES)
        assert np.array_equal(rows, 1 + pending[:, 1] * rules.CANDIDATES + k)  # every pending point's candidate k
        tried.append([tuple(p) for p in pending])
        return np.array([100 * k + i if accept.get(tuple(p)) == k else -1 for i, p in enumerate(pending)])

    chosen = rules.candidate_rounds([3, 1], attempt)
    assert tried[0] == [(0, 0), (0, 1), (0, 2), (1, 0)]  # group-major
    assert tried[1] == [(0, 1), (0, 2), (1, 0)] and tried[2] == [(0, 1), (0, 2)] and len(tried) == rules.CANDIDATES
    assert chosen.tolist() == [[0, 200, -1], [102, -1, -1]]


def test_kept_rows_are_group_major_benchmark_first():
    owner, point_id, handle = rules.kept_rows([None], np.array([7, -1]), np.array([[3, -1, 4], [-1, 5, -1]]))
    assert owner.tolist() == [0, 0, 0, 1] and point_id.tolist() == [0, 1, 3, 2] and handle.tolist() == [7, 3, 4, 5]
    draw = type("D", (), {"index": 4})()
    with pytest.raises(RuntimeError, match="groups 4..4: no benchmark or point is seen"):
        rules.kept_rows([draw], np.array([-1]), np.array([[-1, -1]]))


@pytest.fixture(scope="module")
def plan():
    config = load_config(overrides=["data.groups=4"])
    return Plan(config.scene, config.data, config.seed)


def test_true_joints_and_readings_are_the_same_on_numpy_and_jax(plan):
    rng = np.random.default_rng(1)
    q, head = rng.normal(0, 0.3, plan.model.nq), rng.normal(0, 0.1, 2)
    q_true = plan.true_joints(q, head)
    assert np.array_equal(q_true[plan.head_adr], head)
    np.testing.assert_array_equal(np.delete(q_true, plan.head_adr), np.delete(q + plan.offsets, plan.head_adr))
    np.testing.assert_allclose(jax.jit(plan.true_joints)(jnp.asarray(q, jnp.float32), jnp.asarray(head, jnp.float32)),
                               q_true, atol=1e-6)
    enc = plan.encoders(q_true[None])
    step = 2 * np.pi / 2**plan.scene.encoder_bits
    assert np.allclose(enc / step, np.round(enc / step)) and np.abs(enc - (q_true - plan.offsets)).max() <= step / 2


def test_a_groups_draw_is_a_function_of_seed_and_index(plan):
    a, b = plan.draw(2), plan.draw(2)
    assert np.array_equal(a.offsets, b.offsets) and np.array_equal(a.alignment, b.alignment)
    assert not np.array_equal(plan.draw(3).offsets[1:4], a.offsets[1:4])
    assert a.offsets.shape == (1 + a.points * rules.CANDIDATES, 3) and np.all(a.offsets[0] == 0)
    assert plan.draw(10).split == 0  # beyond data.groups (an online source's groups): training groups


def test_chunks_cover_every_row_in_calls_of_one_size():
    calls = rules.chunks(7, 3)
    assert [rows.tolist() for rows, _ in calls] == [[0, 1, 2], [3, 4, 5], [6, 6, 6]]
    assert [n for _, n in calls] == [3, 3, 1]


def test_the_data_package_imports_nothing_above_it():
    """Data flows sim -> data -> train: generating a dataset imports neither the trainer nor the whole config."""
    import subprocess
    import sys

    code = ("import sys, research.data.generate; print(sorted(m for m in sys.modules if m.startswith("
            "('research.train', 'research.model', 'research.evaluate', 'research.config'))))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip() == "[]"

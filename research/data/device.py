"""Measurement groups with every per-point step on the accelerator (`data.pipeline: device`).

The host pipeline (`Generator.batch`) checks, labels and perturbs each data point with CPU MuJoCo and numpy;
at thousands of points per second that Python work, not the IK or the renderer, is the limit. Here only the
groups' random draws stay on the host (the host pipeline's own draws, `Generator.draw`); the rest runs as
jitted JAX on the default device, on MJX kinematics with each group's model fields:

1. at the home pose: each group's tool tip in the hand frame (its grasp) and its slot pose (its fixture);
   from them the benchmark's true ee pose (tip on the slot centre, plus the alignment noise);
2. the benchmark: batched IK of the true robot, its encoder readings, the nominal ee pose there;
3. candidate rounds, as in the host pipeline: round k solves candidate k of every point still without a
   placement (the nominal ee moved by the candidate's offset at fixed orientation), then keeps it if the IK
   reached it and both cameras see tip and slot (`in_views`, the same test as `placement.in_views`);
4. the kept samples: labels from the nominal model at the encoder readings, Warp renders with the sample's
   group fields, exposure and Gaussian sensor noise from a JAX key per sample (group seed, row).

Same selection rule as the host pipeline, but in float32 and with JAX's noise generator, so a point at the
edge of a view or of the IK tolerance can go the other way and the images' noise differs: the dataset is
its own (its own key), drawn from the same distribution. Runs on one device (the first).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx
from mujoco.mjx._src import math as mjx_math

from research.data import generate
from research.data.batched_ik import kinematics_only
from research.data.config import DataConfig
from research.seeding import stream
from research.sim import cameras, placement, randomize, robot, world

BODY_FIELDS = ("body_pos", "body_quat")  # the group fields that move frames (grasp, fixture, screws)


@dataclass
class DeviceSamples:
    """A batch's kept samples, group-major and in row order within a group, on the device. Every array has
    the batch's fixed capacity of rows (so that nothing recompiles between batches); the first
    `sum(group_sizes)` are the samples."""

    arrays: dict[str, jax.Array]  # the dataset's arrays (schema names) plus 'split' and 'q_true' (., nq)
    group_sizes: np.ndarray  # (groups,) samples kept per group, in batch order

    def block_until_ready(self) -> "DeviceSamples":
        jax.block_until_ready(self.arrays)
        return self

    def to_groups(self) -> list[dict[str, np.ndarray]]:
        """Per group, its samples as host arrays (what `DatasetWriter.append_group` takes)."""
        n = int(np.sum(self.group_sizes))
        host = {name: np.asarray(value)[:n] for name, value in self.arrays.items()}
        bounds = np.cumsum([0, *self.group_sizes])
        return [{name: value[a:b] for name, value in host.items()} for a, b in zip(bounds, bounds[1:])]


class DevicePipeline:
    """The per-point work of one `Generator` (its nominal world, robot instance, IK and Warp renderer)."""

    def __init__(self, gen: generate.Generator):
        self.gen, self.model = gen, gen.model
        self.mx = mjx.put_model(kinematics_only(self.model))
        self.blank = mjx.make_data(self.mx)
        site = lambda name: self.model.site(name).id  # noqa: E731
        self.ee_id, self.tip_id = site(world.EE_SITE), site(world.TIP_SITE)
        self.slot_ids = {s: site(world.slot_site(s)) for s in gen.scene.screws}
        self.cam_ids = np.array([self.model.camera(c).id for c in world.CAMERAS])
        k = [cameras.crop_intrinsics(c, gen.scene.image_scale) for c in world.CAMERAS]
        self.intrinsics = jnp.array([[i.fx, i.fy, i.cx, i.cy, i.width, i.height] for i in k])
        self.offsets = jnp.asarray(gen.offsets, jnp.float32)
        self.bits = gen.scene.encoder_bits
        self.head_adr, self.arm_adr = jnp.asarray(gen.head_adr), jnp.asarray(gen.arm_adr)
        self.noise_std = gen.scene.camera_noise_std
        self.size = gen.data_cfg.batch_groups
        self._bench = jax.jit(self._bench_fn)
        self._candidates = jax.jit(self._candidates_fn)
        self._chunk = jax.jit(self._chunk_fn)
        self._put = jax.jit(lambda buffer, rows, at: jax.lax.dynamic_update_slice_in_dim(buffer, rows, at, 0),
                            donate_argnums=0)  # rows into a fixed-size buffer at a traced row: compiles once
        self.capacity = batch_capacity(gen.data_cfg)

    # ---- kinematics (traceable, one problem) -------------------------------------------------------------
    def _frames(self, body_pos, body_quat, qpos):
        """MJX kinematics with one group's body fields: site positions (nsite, 3), rotations (nsite, 3, 3),
        camera positions (ncam, 3) and rotations (ncam, 3, 3), world frame."""
        mx = self.mx.tree_replace({"body_pos": body_pos, "body_quat": body_quat})
        d = mjx.kinematics(mx, self.blank.replace(qpos=qpos))
        rot = d.xmat[mx.cam_bodyid]
        cam_pos = d.xpos[mx.cam_bodyid] + jnp.einsum("nij,nj->ni", rot, mx.cam_pos)
        cam_mat = jnp.einsum("nij,njk->nik", rot, jax.vmap(mjx_math.quat_to_mat)(mx.cam_quat))
        return d.site_xpos, d.site_xmat.reshape(-1, 3, 3), cam_pos, cam_mat

    def _ee_nominal(self, qpos):
        """Nominal-model ee position (3,) and rotation (3, 3) at joint angles `qpos` (the encoders' frame)."""
        d = mjx.kinematics(self.mx, self.blank.replace(qpos=qpos))
        return d.site_xpos[self.ee_id], d.site_xmat[self.ee_id].reshape(3, 3)

    def _encoders(self, q_true):
        return robot.read_encoders(q_true, self.offsets, self.bits)

    def _seen(self, fields, slot_pos, q_true):
        """(both cameras see tip and slot, true tip minus slot centre (3,) m) at true joints `q_true`."""
        site_pos, _, cam_pos, cam_mat = self._frames(*fields, q_true)
        tip = site_pos[self.tip_id]
        points = jnp.stack([tip, slot_pos])
        seen = jax.vmap(in_views, (0, 0, None, 0))(cam_pos[self.cam_ids], cam_mat[self.cam_ids], points,
                                                   self.intrinsics)
        return jnp.all(seen), tip - slot_pos

    # ---- the batch's steps (jitted) -----------------------------------------------------------------------
    def _bench_fn(self, fields, slot_id, misalignment, noise, head_q0):
        """Per group: the true benchmark IK and what the controller reads there. Returns the benchmark's true
        joints (with the group's head angles `head_q0`), whether the IK reached it, the encoder readings, the
        nominal ee position and rotation there, whether both cameras see tip and slot, the true tip-to-slot
        offset (m) and the slot centre (m, torso frame)."""
        home = jnp.asarray(self.gen.home, jnp.float32)

        def one(body_pos, body_quat, slot_id, rotvec, noise, head):
            site_pos, site_mat, _, _ = self._frames(body_pos, body_quat, home)
            ee_pos, ee_mat = site_pos[self.ee_id], site_mat[self.ee_id]
            tip_in_ee = ee_mat.T @ (site_pos[self.tip_id] - ee_pos)
            tool_in_ee = ee_mat.T @ site_mat[self.tip_id]
            slot_pos, slot_mat = site_pos[slot_id], site_mat[slot_id]
            tip_home = site_mat[self.tip_id]
            axis = _rotation_matrix(rotvec) @ slot_mat[:, 2]
            tip_mat = _minimal_rotation(tip_home[:, 2], axis) @ tip_home
            target_mat = tip_mat @ tool_in_ee.T
            target_pos = slot_pos + noise - target_mat @ tip_in_ee
            q, pos_err, rot_err = self.gen.ik.solve_one(home, target_pos, target_mat)
            reached = (pos_err < generate.IK_POSITION_TOL) & (rot_err < generate.IK_ROTATION_TOL)
            enc = self._encoders(q)
            nom_pos, nom_mat = self._ee_nominal(enc)
            q_true = (enc + self.offsets).at[self.head_adr].set(head)
            seen, true_offset = self._seen((body_pos, body_quat), slot_pos, q_true)
            return q_true, reached, enc, nom_pos, nom_mat, seen, true_offset, slot_pos

        return jax.vmap(one)(*fields, slot_id, misalignment, noise, head_q0)

    def _candidates_fn(self, fields, slot_pos, enc, nom_pos, nom_mat, offset, head):
        """One candidate per row (the groups' values already gathered per row): its true joints, whether it
        is kept (IK reached and seen) and its true offset."""

        def one(body_pos, body_quat, slot_pos, enc, nom_pos, nom_mat, offset, head):
            q, pos_err, rot_err = self.gen.ik.solve_one(enc, nom_pos + offset, nom_mat)
            reached = (pos_err < generate.IK_POSITION_TOL) & (rot_err < generate.IK_ROTATION_TOL)
            q_true = (q + self.offsets).at[self.head_adr].set(head)
            seen, true_offset = self._seen((body_pos, body_quat), slot_pos, q_true)
            return q_true, reached & seen, true_offset

        return jax.vmap(one)(*fields, slot_pos, enc, nom_pos, nom_mat, offset, head)

    def _chunk_fn(self, q_true, enc_bench, nom_bench, fields, seed, slot, exposure):
        """One render chunk of samples (B = data.render_batch): encoder readings and labels at true joints
        `q_true` (B, nq) whose benchmark read `enc_bench` (B, nq) with nominal ee position `nom_bench` (B, 3)
        m; their views in their groups' worlds (`fields`, per sample) with exposure gain `exposure` (B,) and
        Gaussian noise (0-255 units) from key (group `seed`, `slot`)."""
        enc = self._encoders(q_true)
        out = {"head_angles": enc[:, self.head_adr], "q_arm": enc[:, self.arm_adr],
               "q_arm_bench": enc_bench[:, self.arm_adr], "label": self._labels(enc, nom_bench)}
        keys = jax.vmap(lambda s, r: jax.random.fold_in(jax.random.key(s), r))(seed, slot)
        for cam, views in self.gen.renderer.pixels(q_true, fields).items():
            out[f"images/{cam}"] = jax.vmap(self._sensor)(views, keys, exposure)
        return out

    def _labels(self, enc, nom_bench):
        """Labels (B, 3) m: the nominal ee at encoder readings `enc` (B, nq) minus the benchmark's `nom_bench`."""
        return jax.vmap(lambda q: self._ee_nominal(q)[0])(enc) - nom_bench

    def _sensor(self, view, key, gain):
        """One view's exposure `gain` and Gaussian noise (0-255 units) from `key`, rounded to uint8."""
        image = view.astype(jnp.float32) * gain
        if self.noise_std > 0:
            image = image + self.noise_std * jax.random.normal(key, view.shape, jnp.float32)
        return jnp.clip(jnp.rint(image), 0, 255).astype(jnp.uint8)

    # ---- one batch of groups ------------------------------------------------------------------------------
    def samples(self, start: int, stop: int, timings: dict[str, float] | None = None) -> DeviceSamples:
        """The kept samples of groups start..stop-1, left on the device. Given `timings`, each stage waits for
        the device and adds its seconds there (draws, benchmark, candidates, samples): slower, for profiling."""
        clock = _Clock(timings)
        draws = [self.gen.draw(i) for i in range(start, stop)]
        if len(draws) > self.size:
            raise ValueError(f"batch of {len(draws)} groups exceeds data.batch_groups = {self.size}")
        padded = draws + [draws[-1]] * (self.size - len(draws))  # padding groups are dropped: one compiled size
        n = len(draws)
        fields = {name: jnp.asarray(v) for name, v in
                  randomize.batch_fields(self.gen.render_model, [d.params for d in padded]).items()}
        body = tuple(fields[name] for name in BODY_FIELDS)
        rows = 1 + self.gen.data_cfg.points_max * generate.CANDIDATES
        offsets = jnp.asarray(np.stack([_pad_rows(d.offsets, rows) for d in padded]), jnp.float32)
        head_q = jnp.asarray(np.stack([_pad_rows(d.head_q, rows) for d in padded]), jnp.float32)
        clock.lap("draws", head_q)
        q_bench, reached, enc_bench, nom_pos, nom_mat, seen, true_bench, slot_pos = self._bench(
            body, jnp.array([self.slot_ids[d.screw] for d in padded]),
            jnp.asarray(np.stack([d.params.misalignment for d in padded]), jnp.float32),
            jnp.asarray(np.stack([self.gen.alignment_noise(d.index) for d in padded]), jnp.float32), head_q[:, 0])
        clock.lap("benchmark", q_bench)
        failed = [d.index for d, ok in zip(draws, np.asarray(reached)[:n]) if not ok]
        if failed:
            raise RuntimeError(f"groups {failed}: the benchmark IK failed; the target is out of reach "
                               "(check scene.fixture_range and the work point)")
        q_buffer, t_buffer, chosen = self._place(draws, body, slot_pos, enc_bench, nom_pos, nom_mat, offsets, head_q)
        clock.lap("candidates", q_buffer)
        # The benchmarks go after the candidates' rows; `table` indexes the buffers.
        at = len(q_buffer) - self.size
        q_buffer, t_buffer = self._put(q_buffer, q_bench, at), self._put(t_buffer, true_bench, at)
        # Kept samples, group-major: the benchmark (if seen), then each placed point in point order.
        table = np.concatenate([np.where(np.asarray(seen)[:n], at + np.arange(n), -1)[:, None], chosen], axis=1)
        keep = table >= 0
        if not keep.any():
            raise RuntimeError(f"groups {start}..{stop - 1}: no benchmark or point is seen by both cameras")
        owner, slot = np.nonzero(keep)
        source = _pad_rows(table[keep], self.capacity)
        out = self._assemble(draws, q_buffer[source], t_buffer[source], owner, slot, enc_bench, nom_pos, fields)
        clock.lap("samples", out.arrays)
        return out

    def _place(self, draws: list, body: tuple, slot_pos, enc_bench, nom_pos, nom_mat, offsets, head_q):
        """Candidate rounds, as `Generator._place_points`: round k solves candidate k of every point that has
        no placement yet, in one chunk of one of two fixed sizes (one candidate per point of a full batch, or
        a quarter of that when few are left). Returns buffers of true joints (R, nq) and true offsets (R, 3)
        holding every round's results and, in their last `data.batch_groups` rows, room for the benchmarks;
        and `chosen` (groups, points_max), each point's kept row in them or -1."""
        points_max = self.gen.data_cfg.points_max
        pending = np.argwhere([[p < d.points for p in range(points_max)] for d in draws])  # (group, point)
        chosen = -np.ones((len(draws), points_max), int)
        full = self.size * points_max  # >= the pending points of any round: one chunk per round
        rows = generate.CANDIDATES * full + self.size
        q_buffer, t_buffer, done = jnp.zeros((rows, self.model.nq)), jnp.zeros((rows, 3)), 0
        for k in range(generate.CANDIDATES):
            if not len(pending):
                break
            size = full if len(pending) > full // 4 else max(1, full // 4)
            g, p = _pad_rows(pending, size).T
            row = 1 + p * generate.CANDIDATES + k
            q_true, kept, true_offset = self._candidates(
                (body[0][g], body[1][g]), slot_pos[g], enc_bench[g], nom_pos[g], nom_mat[g], offsets[g, row],
                head_q[g, row])
            q_buffer, t_buffer = self._put(q_buffer, q_true, done), self._put(t_buffer, true_offset, done)
            kept = np.asarray(kept)[:len(pending)]
            chosen[pending[kept, 0], pending[kept, 1]] = done + np.flatnonzero(kept)
            pending, done = pending[~kept], done + size
        return q_buffer, t_buffer, chosen

    def _assemble(self, draws: list, q_true: jax.Array, true_offset: jax.Array, owner: np.ndarray,
                  slot: np.ndarray, enc_bench: jax.Array, nom_pos: jax.Array, fields: dict) -> DeviceSamples:
        """Labels, renders and sensor effects of the kept samples (true joints and offsets padded to the
        capacity; `owner` the group in the batch and `slot` 0 for a benchmark, 1 + point index for a point, of
        each of the N kept), in chunks of `data.render_batch` samples written into capacity-sized arrays."""
        seed = jnp.asarray([stream(self.gen.config.seed, "noise", d.index, 1).integers(2**31) for d in draws])
        exposure = jnp.asarray([d.params.exposure for d in draws], jnp.float32)
        n, size = len(owner), self.gen.renderer.batch_size
        owner, slot = _pad_rows(owner, self.capacity), _pad_rows(slot, self.capacity)
        arrays = {}
        for a in range(0, n, size):
            index = np.arange(a, a + size)
            g = jnp.asarray(owner[index])
            chunk = self._chunk(q_true[index], enc_bench[g], nom_pos[g], {k: v[g] for k, v in fields.items()},
                                seed[g], jnp.asarray(slot[index]), exposure[g])
            if not arrays:
                arrays = {k: jnp.zeros((self.capacity, *v.shape[1:]), v.dtype) for k, v in chunk.items()}
            arrays = {k: self._put(arrays[k], v, a) for k, v in chunk.items()}
        per_group = lambda values: jnp.asarray(np.array(values)[owner])  # noqa: E731
        arrays.update({"true_offset": true_offset, "q_true": q_true, "group": per_group([d.index for d in draws]),
                       "screw": per_group([d.screw for d in draws]), "split": per_group([d.split for d in draws])})
        return DeviceSamples(arrays, np.bincount(owner[:n], minlength=len(draws)))

    def groups(self, start: int, stop: int) -> list[dict[str, np.ndarray]]:
        """`Generator.groups` of this pipeline: the samples of groups start..stop-1 on the host."""
        return self.samples(start, stop).to_groups()


def batch_capacity(cfg: DataConfig) -> int:
    """Rows of a batch's arrays: the samples `data.batch_groups` groups can keep, rounded up to whole render
    chunks, so that every chunk is written in place (no larger buffer to trim: at 640x480 that copy needed
    5.7 GiB per camera)."""
    chunk = cfg.render_batch
    return -(-cfg.batch_groups * (1 + cfg.points_max) // chunk) * chunk


def in_views(cam_pos, cam_mat, points, intrinsics, margin: float = placement.VIEW_MARGIN):
    """True if all `points` (n, 3) m project inside one camera's view (`placement.in_views`, traceable):
    camera at `cam_pos` (3,) with axes `cam_mat` (3, 3), intrinsics (fx, fy, cx, cy, width, height)."""
    fx, fy, cx, cy, width, height = intrinsics
    p = (points - cam_pos) @ cam_mat  # camera frame; the camera looks along its -z
    depth = -p[:, 2]
    u, v = cx + fx * p[:, 0] / depth, cy - fy * p[:, 1] / depth
    inside = ((u >= margin * width) & (u <= (1 - margin) * width)
              & (v >= margin * height) & (v <= (1 - margin) * height))
    return jnp.all((depth > 0) & inside)


class _Clock:
    """Adds the seconds since the last lap to `timings[stage]` once `wait_for` is ready (no-op without timings)."""

    def __init__(self, timings: dict[str, float] | None):
        self.timings, self.last = timings, time.perf_counter()

    def lap(self, stage: str, wait_for) -> None:
        if self.timings is None:
            return
        jax.block_until_ready(wait_for)
        now = time.perf_counter()
        self.timings[stage] = self.timings.get(stage, 0.0) + now - self.last
        self.last = now


def _pad_rows(a: np.ndarray, rows: int) -> np.ndarray:
    """`a` with copies of its last row appended up to `rows` rows."""
    return np.concatenate([a, np.repeat(a[-1:], rows - len(a), 0)])


def _rotation_matrix(rotvec):
    """3x3 rotation of rotation vector `rotvec` (rad), Rodrigues' formula (traceable)."""
    angle = jnp.linalg.norm(rotvec)
    axis = rotvec / jnp.maximum(angle, 1e-12)
    k = jnp.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return jnp.eye(3) + jnp.sin(angle) * k + (1 - jnp.cos(angle)) * k @ k


def _minimal_rotation(a, b):
    """The smallest rotation taking unit vector `a` onto unit vector `b` (`generate.minimal_rotation`)."""
    cross = jnp.cross(a, b)
    norm = jnp.linalg.norm(cross)
    return _rotation_matrix(cross / jnp.maximum(norm, 1e-12) * jnp.arctan2(norm, a @ b))

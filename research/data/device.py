"""The device executor of the measurement-group plan (`data.pipeline: device`): jitted JAX on MJX.

The host executor checks, labels and perturbs each data point with CPU MuJoCo and numpy; at thousands of
points per second that Python work, not the IK or the renderer, is the limit. Here only the groups' draws
(`Plan.draw`) stay on the host; the rest runs as jitted JAX on the default device, on MJX kinematics with
each group's model fields, by `research.data.plan`'s rules:

1. at the home pose: each group's frames, and from them its benchmark's true ee pose (`plan.bench_target`);
2. the benchmark: batched IK of the true robot, its encoder readings, the nominal ee pose there;
3. candidate rounds (`plan.candidate_rounds`): each round's IK in calls of `Plan.ik_call_size` targets, a
   candidate kept if the IK reached it and both cameras see tip and slot (`cameras.in_view`) and, with
   `data.beside_head` or visited points (`Plan.tool_clearance`), the tool is clear (`plan.ToolClearance`: the
   one step on the host, a contact query per candidate the views kept);
4. the kept samples (`plan.kept_rows`): labels from the nominal model at the encoder readings, Warp renders
   with the sample's group fields, exposure and camera noise (`render.exposed`) from a JAX key per sample
   and camera (the group's noise seed, the sample's point id, the camera).

Same rules as the host executor, but in float32: a point at the edge of a view or of the IK tolerance can
go the other way, and the noise comes from JAX's generator, so the dataset is its own (its own key), drawn
from the same distribution. Every array has a fixed size per config (a batch is padded to
`data.batch_groups` groups), so nothing compiles after the first batch. Runs on one device (the first).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import jax
import jax.numpy as jnp
import numpy as np
from mujoco import mjx
from mujoco.mjx._src import math as mjx_math

from research.data import plan as rules
from research.data.batched_ik import put_kinematics_model
from research.data.config import DataConfig
from research.data.plan import Plan
from research.sim import cameras, fovea, placement, randomize, render, world

BODY_FIELDS = ("body_pos", "body_quat")  # the group fields that move frames (grasp, fixture, screws)


@dataclass
class DeviceSamples:
    """A batch's kept samples, group-major and in row order within a group, on the device. Every array has
    the batch's fixed capacity of rows (so that nothing recompiles between batches); the first
    `sum(group_sizes)` are the samples."""

    arrays: dict[str, jax.Array]  # the dataset's arrays (schema names) plus 'q_true' (., nq)
    group_sizes: np.ndarray  # (groups,) samples kept per group, in batch order

    def block_until_ready(self) -> "DeviceSamples":
        jax.block_until_ready(self.arrays)
        return self

    def to_groups(self) -> list[dict[str, np.ndarray]]:
        """Per group, its samples as host arrays (what `DatasetWriter.append_group` takes)."""
        n = int(np.sum(self.group_sizes))
        return rules.per_group({name: np.asarray(value)[:n] for name, value in self.arrays.items()}, self.group_sizes)


class DeviceExecutor:
    """Generates batches of groups of one `Plan` on the default JAX device, with the Warp renderer."""

    def __init__(self, plan: Plan):
        self.plan, self.model = plan, plan.model
        self.renderer = plan.renderer()  # Warp: DataConfig requires data.renderer 'warp' for this pipeline
        self.ik = plan.batched_ik()
        self.ik_size = plan.ik_call_size()
        self.clearance = plan.tool_clearance()
        self.mx = put_kinematics_model(self.model)
        self.blank = mjx.make_data(self.mx)
        site = lambda name: self.model.site(name).id  # noqa: E731
        self.ee_id, self.tip_id = site(world.EE_SITE), site(world.TIP_SITE)
        self.slot_ids = {s: site(world.slot_site(s)) for s in plan.scene.screws}
        self.cam_ids = [self.model.camera(c).id for c in world.CAMERAS]
        self.intrinsics = [cameras.crop_intrinsics(c, plan.scene.image_scale) for c in world.CAMERAS]
        self.home = jnp.asarray(plan.home, jnp.float32)
        self.noise_std = plan.scene.camera_noise_std
        self.noise = jnp.asarray(render.noise_table(float(self.noise_std)))
        self.size = plan.data.batch_groups
        self._targets = jax.jit(jax.vmap(self._target))
        self._bench = jax.jit(jax.vmap(self._bench_one))
        self._candidates = jax.jit(jax.vmap(self._candidate))
        self._chunk = jax.jit(self._chunk_fn)
        self._put = jax.jit(lambda buffer, rows, at: jax.lax.dynamic_update_slice_in_dim(buffer, rows, at, 0),
                            donate_argnums=0)  # rows into a fixed-size buffer at a traced row: compiles once
        # Rows of the candidates' buffers: every round's IK calls when every point of a full batch is pending.
        self.round_rows = -(-self.size * plan.data.points_max // self.ik_size) * self.ik_size
        self.capacity = batch_capacity(plan.data)
        self.windows = fovea.WarpWindows(self.renderer.model, plan.scene, plan.data.render_batch) \
            if plan.scene.fovea.size else None  # the fovea windows, where the config has a fovea
        self.grids = [fovea.grid(c, plan.scene) for c in world.CAMERAS] if self.windows is not None else []

    def close(self) -> None:
        self.renderer.close()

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

    def _seen(self, body_pos, body_quat, slot_pos, q_true):
        """(both cameras see tip and slot, true tip minus slot centre (3,) m) at true joints `q_true`."""
        site_pos, _, cam_pos, cam_mat = self._frames(body_pos, body_quat, q_true)
        points = jnp.stack([site_pos[self.tip_id], slot_pos])
        seen = [cameras.in_view(k, cam_pos[c], cam_mat[c], points, placement.VIEW_MARGIN)
                for k, c in zip(self.intrinsics, self.cam_ids)]
        return jnp.all(jnp.stack(seen)), points[0] - slot_pos

    # ---- one problem of each jitted step (vmapped over groups or candidates) ------------------------------
    def _target(self, body_pos, body_quat, slot_id, misalignment, alignment):
        """A group's benchmark target (ee position (3,) m, rotation (3, 3)) and its slot centre (3,) m."""
        site_pos, site_mat, _, _ = self._frames(body_pos, body_quat, self.home)
        ids = (self.ee_id, self.tip_id, slot_id)
        frames = [a for i in ids for a in (site_pos[i], site_mat[i])]
        return (*rules.bench_target(*frames, misalignment, alignment), site_pos[slot_id])

    def _bench_one(self, body_pos, body_quat, slot_pos, target_pos, target_mat, head):
        """A group's benchmark: the true robot's IK from the home pose; whether it reached the target, the
        encoder readings there, the nominal ee position and rotation at them, the benchmark row's true joints
        (head turned to `head`), whether both cameras see tip and slot, and the true tip-to-slot offset (m)."""
        q, pos_err, rot_err = self.ik.solve_one(self.home, target_pos, target_mat)
        enc = self.plan.encoders(q)
        nom_pos, nom_mat = self._ee_nominal(enc)
        q_true = self.plan.true_joints(enc, head)
        seen, true_offset = self._seen(body_pos, body_quat, slot_pos, q_true)
        return rules.reached(pos_err, rot_err), enc, nom_pos, nom_mat, q_true, seen, true_offset

    def _candidate(self, body_pos, body_quat, slot_pos, enc, nom_pos, nom_mat, offset, head):
        """A candidate: IK of the nominal ee moved by `offset` (m) at the nominal orientation, from the
        benchmark's readings `enc`; its true joints, whether it is kept (reached and seen), its true offset."""
        q, pos_err, rot_err = self.ik.solve_one(enc, nom_pos + offset, nom_mat)
        q_true = self.plan.true_joints(q, head)
        seen, true_offset = self._seen(body_pos, body_quat, slot_pos, q_true)
        return q_true, rules.reached(pos_err, rot_err) & seen, true_offset

    def _chunk_fn(self, q_true, enc_bench, nom_bench, fields, seed, point_id, exposure):
        """One render chunk of samples (B = data.render_batch): `Plan.readings` at true joints `q_true` (B, nq)
        whose benchmark read `enc_bench` (B, nq) with nominal ee position `nom_bench` (B, 3) m; their views in
        their groups' worlds (`fields`, per sample) with exposure gain `exposure` (B,) and camera noise from
        key (group noise `seed`, `point_id`, camera)."""
        out = self.plan.readings(q_true, enc_bench, nom_bench, jax.vmap(lambda q: self._ee_nominal(q)[0]))
        keys = jax.vmap(lambda s, p: jax.random.fold_in(jax.random.key(s), p))(seed, point_id)
        for c, (cam, views) in enumerate(self.renderer.pixels(q_true, fields).items()):
            camera_keys = jax.vmap(lambda key: jax.random.fold_in(key, c))(keys)
            out[f"images/{cam}"] = jax.vmap(self._sensor)(views, camera_keys, exposure)
        if self.windows is not None:  # the fovea: windows where the nominal model at the readings puts the tip
            origins = jax.vmap(self._fovea_origin)(self.plan.encoders(q_true))
            for c, (cam, views) in enumerate(self.windows.pixels(q_true, fields, origins).items()):
                camera_keys = jax.vmap(lambda key: jax.random.fold_in(key, len(world.CAMERAS) + c))(keys)
                out[f"fovea/{cam}"] = jax.vmap(self._sensor)(views, camera_keys, exposure)
            out["fovea_origin"], out["fovea_centre"] = origins, fovea.centre_feature(origins, self.plan.scene)
        return out

    def _fovea_origin(self, enc):
        """int32 (4,): the fovea windows' origins (x0, y0), head then torso, at encoder readings `enc` (nq,): the
        nominal model's tool tip projected into each camera's fovea grid (`research.sim.fovea`)."""
        site_pos, _, cam_pos, cam_mat = self._frames(self.mx.body_pos, self.mx.body_quat, enc)
        tip = site_pos[self.tip_id]
        return jnp.concatenate([fovea.window_origin(k, self.plan.scene.fovea.size,
                                                    cameras.pixel(k, cam_pos[c], cam_mat[c], tip))
                                for k, c in zip(self.grids, self.cam_ids)])

    def _sensor(self, view, key, gain):
        """One view with exposure `gain` and camera noise drawn from `key` (`render.exposed`)."""
        if self.noise_std <= 0:
            return render.exposed(view, gain, 0.0)
        return render.exposed(view, gain, self.noise[jax.random.bits(key, view.shape, jnp.uint16)])

    # ---- one batch of groups ------------------------------------------------------------------------------
    def groups(self, start: int, stop: int) -> list[dict[str, np.ndarray]]:
        """The samples of groups start..stop-1 on the host (`groups_at`)."""
        return self.groups_at(range(start, stop))

    def groups_at(self, indices: Sequence[int]) -> list[dict[str, np.ndarray]]:
        """The samples of the groups `indices` on the host (one dict per group, as `HostExecutor.groups_at`)."""
        return self.samples_at(indices).to_groups()

    def samples(self, start: int, stop: int, timings: dict[str, float] | None = None) -> DeviceSamples:
        """The kept samples of groups start..stop-1 (`samples_at`)."""
        return self.samples_at(range(start, stop), timings)

    def samples_at(self, indices: Sequence[int], timings: dict[str, float] | None = None) -> DeviceSamples:
        """The kept samples of the groups `indices` (at most `data.batch_groups`; any indices, beyond the
        dataset's too), left on the device. Given `timings`, each stage waits for the device and adds its
        seconds there (draws, benchmark, candidates, sample inputs, renders): slower, for profiling."""
        clock = _Clock(timings)
        draws = [self.plan.draw(i) for i in indices]
        if not 1 <= len(draws) <= self.size:
            raise ValueError(f"batch of {len(draws)} groups: must be 1 to data.batch_groups = {self.size}")
        padded = draws + [draws[-1]] * (self.size - len(draws))  # padding groups are dropped: one compiled size
        n = len(draws)
        fields = {name: jnp.asarray(v) for name, v in
                  randomize.batch_fields(self.renderer.model, [d.params for d in padded]).items()}
        body = tuple(fields[name] for name in BODY_FIELDS)
        rows = 1 + self.plan.data.points_max * rules.CANDIDATES
        offsets = jnp.asarray(np.stack([rules.pad_rows(d.offsets, rows) for d in padded]), jnp.float32)
        head_q = jnp.asarray(np.stack([rules.pad_rows(d.head_q, rows) for d in padded]), jnp.float32)
        clock.lap("draws", head_q)
        target_pos, target_mat, slot_pos = self._targets(
            *body, jnp.array([self.slot_ids[d.screw] for d in padded]),
            *(jnp.asarray(np.stack(a), jnp.float32) for a in ([d.params.misalignment for d in padded],
                                                              [d.alignment for d in padded])))
        calls = [self._bench(*(a[g] for a in (*body, slot_pos, target_pos, target_mat)), head_q[g, 0])
                 for g, _ in rules.chunks(self.size, self.ik_size)]
        reached, enc_bench, nom_pos, nom_mat, q_bench, seen, true_bench = (
            jnp.concatenate(parts)[:self.size] for parts in zip(*calls))
        clock.lap("benchmark", q_bench)
        rules.check_benchmarks(draws, np.asarray(reached)[:n])
        q_buffer, t_buffer, chosen = self._place(draws, body, slot_pos, enc_bench, nom_pos, nom_mat, offsets, head_q)
        clock.lap("candidates", q_buffer)
        at = len(q_buffer) - self.size  # the benchmarks go after the candidates' rows
        q_buffer, t_buffer = self._put(q_buffer, q_bench, at), self._put(t_buffer, true_bench, at)
        bench = np.where(np.asarray(seen)[:n], at + np.arange(n), -1)
        owner, point_id, source = rules.kept_rows(draws, bench, chosen)
        source = rules.pad_rows(source, self.capacity)
        return self._assemble(draws, q_buffer[source], t_buffer[source], owner, point_id, enc_bench, nom_pos, fields,
                              clock)

    def _place(self, draws: list, body: tuple, slot_pos, enc_bench, nom_pos, nom_mat, offsets, head_q):
        """`plan.candidate_rounds` on the device: each round's pending candidates in IK calls of `ik_size`,
        their results written into buffers of true joints (R, nq) and true offsets (R, 3) that hold every
        round's calls and, in their last `data.batch_groups` rows, room for the benchmarks. Returns the
        buffers and the rounds' choice (groups, points): each point's row in them, or -1."""
        buffer_rows = rules.CANDIDATES * self.round_rows + self.size
        q_buffer, t_buffer = jnp.zeros((buffer_rows, self.model.nq)), jnp.zeros((buffer_rows, 3))
        done = 0
        tool_clear = [self.clearance.for_group(d) for d in draws] if self.clearance is not None else None

        def attempt(pending: np.ndarray, rows: np.ndarray) -> np.ndarray:
            nonlocal q_buffer, t_buffer, done
            handles = np.full(len(pending), -1)
            for index, count in rules.chunks(len(pending), self.ik_size):
                g, row = pending[index, 0], rows[index]
                q_true, kept, true_offset = self._candidates(
                    *(a[g] for a in (*body, slot_pos, enc_bench, nom_pos, nom_mat)), offsets[g, row], head_q[g, row])
                q_buffer, t_buffer = self._put(q_buffer, q_true, done), self._put(t_buffer, true_offset, done)
                kept = np.asarray(kept)[:count]
                if tool_clear is not None:
                    q_host = np.asarray(q_true)
                    kept = np.array([k and tool_clear[i](q) for i, k, q in zip(g, kept, q_host)], bool)
                handles[index[:count][kept]] = done + np.flatnonzero(kept)
                done += self.ik_size
            return handles

        chosen = rules.candidate_rounds([d.points for d in draws], attempt)
        return q_buffer, t_buffer, chosen

    def _assemble(self, draws: list, q_true: jax.Array, true_offset: jax.Array, owner: np.ndarray,
                  point_id: np.ndarray, enc_bench: jax.Array, nom_pos: jax.Array, fields: dict,
                  clock: "_Clock") -> DeviceSamples:
        """Readings, renders and sensor effects of the N kept samples (true joints and offsets padded to the
        capacity; `owner` the group in the batch and `point_id` of each), in chunks of `data.render_batch`
        samples written into capacity-sized arrays. `clock` laps each chunk's inputs ("sample inputs", the
        per-sample rows gathered from the groups') apart from its renders and sensor effects ("renders")."""
        seed = jnp.asarray([self.plan.noise_seed(d.index) for d in draws])
        exposure = jnp.asarray([d.params.exposure for d in draws], jnp.float32)
        n = len(owner)
        owner, point_id = rules.pad_rows(owner, self.capacity), rules.pad_rows(point_id, self.capacity)
        arrays = {}
        for index, _ in rules.chunks(n, self.renderer.batch_size):
            g = jnp.asarray(owner[index])
            inputs = (q_true[index], enc_bench[g], nom_pos[g], {k: v[g] for k, v in fields.items()}, seed[g],
                      jnp.asarray(point_id[index]), exposure[g])
            clock.lap("sample inputs", inputs)
            chunk = self._chunk(*inputs)
            if not arrays:
                arrays = {k: jnp.zeros((self.capacity, *v.shape[1:]), v.dtype) for k, v in chunk.items()}
            arrays = {k: self._put(arrays[k], v, int(index[0])) for k, v in chunk.items()}
            clock.lap("renders", arrays)
        arrays.update({"true_offset": true_offset, "q_true": q_true,
                       **{k: jnp.asarray(v) for k, v in rules.group_columns(draws, owner).items()}})
        clock.lap("sample inputs", arrays)
        return DeviceSamples(arrays, np.bincount(owner[:n], minlength=len(draws)))


_SHARED: dict[tuple, DeviceExecutor] = {}


def shared_executor(scene, data: DataConfig, seed: int) -> DeviceExecutor:
    """The device executor of (scene, data, seed), built once per process and kept: building one traces and
    compiles its programs (seconds on a GPU, minutes on a 2-core CPU) and it holds nothing else between batches,
    so a process that makes several files or trains online on the data of its validation file (sweeps, tests)
    builds it once."""
    key = (repr(scene), repr(data), seed)  # dataclass reprs: every entry's value
    if key not in _SHARED:
        _SHARED[key] = DeviceExecutor(Plan(scene, data, seed))
    return _SHARED[key]


def batch_capacity(data: DataConfig) -> int:
    """Rows of a batch's arrays: the samples `data.batch_groups` groups can keep, rounded up to whole render
    chunks (`data.render_batch`), so that every chunk is written in place (no larger buffer to trim: at 640x480
    that copy needed 5.7 GiB per camera)."""
    chunk = data.render_batch
    return -(-data.batch_groups * (1 + data.points_max) // chunk) * chunk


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

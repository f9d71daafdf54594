"""Measurement groups (paper Sec. II-D), generated in simulation and written to a dataset file.

For each group: randomise the scene (screw, fixture placement, grasp, tool-to-screw misalignment,
lighting, materials, head angles); put the true tool tip on the slot centre (what teleoperation leaves,
up to `data.alignment_noise`) and record the benchmark; then move the end effector, at the benchmark's
orientation *as the controller's model sees it*, by random offsets, and turn the head at random; keep a
point only if tip and screw are in both views (and, with `data.beside_head`, the tool clear of the screw
and the fixture). Each point is recorded as the encoders read it.

Label of a point: `p_ee(q_enc) - p_ee(q_enc_bench)` with the controller's nominal model (the MuJoCo model
without calibration offsets) at the encoder readings: never the simulator's truth. The truth
(tip minus slot centre, torso frame) is stored beside it as `true_offset`.

The true robot is the nominal kinematics at `q_true = q_enc + offsets` (joint zero-point errors), so
one batched IK (`research.data.batched_ik`) serves both the true benchmark and the commanded points.

This module's own pipeline (`data.pipeline: host`) checks, labels and renders each point on the CPU; with
`data.pipeline: device`, `research.data.device` does all of that as jitted JAX on the accelerator, from the
same draws (`Generator.draw`).
"""

from __future__ import annotations

import collections
import json
import multiprocessing
import pathlib
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import mujoco
import numpy as np
from tqdm import tqdm

from research.config import Config, to_yaml
from research.data.batched_ik import BatchedIK
from research.data.dataset import DatasetWriter
from research.data.schema import SPLITS
from research.data.distances import (assign_splits, sample_bands, sample_directions, sample_in_bands,
                                     sample_zone_directions)
from research.runs import provenance
from research.seeding import stream
from research.sim import cameras, placement, randomize, render, robot, world

IK_POSITION_TOL = 2e-5  # m; a point's label is computed from where it really went, so this is loose
IK_ROTATION_TOL = 2e-4  # rad
IK_ITERATIONS = 25  # damped least squares steps; >99% of points converge, rejects are replaced
CANDIDATES = 8  # placements drawn per data point, in its band; the first reachable, visible (clear) one is kept


@dataclass
class Draw:
    """One measurement group's random draws, before any model: its world and where its points should go."""

    index: int
    screw: int
    split: int
    params: randomize.GroupParams
    offsets: np.ndarray  # (1 + P*K, 3) ee displacements from the benchmark, m: row 0 the benchmark (zero),
    #                      then K candidates for each of the P data points (same band), in point order
    head_q: np.ndarray  # (1 + P*K, 2) true head yaw, pitch of each row, rad
    points: int  # data points wanted (besides the benchmark)


@dataclass
class Group(Draw):
    """One planned measurement group before IK: its draws, its world's model and the poses that follow."""

    model: mujoco.MjModel  # the nominal model with this group's randomisation applied
    collider: mujoco.MjModel | None  # the same with the tool's contacts on (data.beside_head), else None
    tip_in_ee: np.ndarray  # (3,) tool tip in the ee frame, m (true grasp)
    tool_in_ee: np.ndarray  # (3, 3) tip-site axes in the ee frame (true grasp)
    slot_pos: np.ndarray  # (3,) slot centre, torso frame, m


class Generator:
    """Holds the nominal world, the robot instance, the IK and the renderer for one dataset."""

    def __init__(self, config: Config):
        self.config = config
        self.scene, self.data_cfg = config.scene, config.data
        self.world = world.build(self.scene)
        self.model = self.world.model
        self.offsets = randomize.sample_robot(self.scene, stream(config.seed, "scene")).joint_offsets
        # Only to check that a point's tool is clear of the screw and fixture: IK and rendering use `model`.
        self.contact_model = world.build(self.scene, tool_contacts=True).model if self.data_cfg.beside_head else None
        self.ik = BatchedIK(self.model, world.EE_SITE, world.ARM_JOINTS, iterations=IK_ITERATIONS,
                            jacobian=self.data_cfg.ik_jacobian)
        self.arm_adr = np.array([self.model.joint(j).qposadr[0] for j in world.ARM_JOINTS])
        self.head_adr = np.array([self.model.joint(j).qposadr[0] for j in world.HEAD_JOINTS])
        self.ee_id = self.model.site(world.EE_SITE).id
        self.home = self._home_pose()
        self.height, self.width = cameras.crop_size(self.scene.image_scale)[::-1]
        self.render_model = randomize.apply(self.model, randomize.sample_group(
            self.scene, stream(config.seed, "scene", 1), self.scene.screws[0]))  # overwritten per group
        self.renderer = render.ClassicRenderer(self.render_model) if self.data_cfg.renderer == "classic" else \
            render.WarpRenderer(self.render_model, self.data_cfg.render_batch)
        self.splits = assign_splits(self.data_cfg, stream(config.seed, "data"), self.data_cfg.groups)
        self.device = None  # the device pipeline (data.pipeline 'device') does the per-point work instead
        if self.data_cfg.pipeline == "device":
            from research.data.device import DevicePipeline

            self.device = DevicePipeline(self)

    # ---- planning (CPU, per group) ------------------------------------------------------------------
    def _home_pose(self) -> np.ndarray:
        """Nominal qpos with the tool tip over the first screw, tool along the screw axis."""
        data = mujoco.MjData(self.model)
        data.qpos[self.head_adr] = self.scene.head_yaw, self.scene.head_pitch
        target = placement.tool_target(self.model, data, self.scene.screws[0], offset=(0, 0, 0.03))
        result = placement.solve_ik(self.model, data, world.TIP_SITE, *target)
        if not result.converged():
            raise RuntimeError(f"cannot place the tool over the work point (IK error {result.position_error:.2e} m)")
        return data.qpos.copy()

    def draw(self, index: int) -> Draw:
        """Group `index`'s random draws (its world, its points' offsets and head angles): no model needed."""
        rng = stream(self.config.seed, "data", index)
        screw = self.scene.screws[index % len(self.scene.screws)]
        params = randomize.sample_group(self.scene, rng, screw)
        points = int(rng.integers(self.data_cfg.points_min, self.data_cfg.points_max + 1))
        bands = np.repeat(sample_bands(self.data_cfg, rng, points), CANDIDATES)
        distances = sample_in_bands(self.data_cfg, rng, bands)
        offsets = distances[:, None] * self._directions(rng, screw, distances)
        offsets = np.concatenate([np.zeros((1, 3)), offsets])
        # Head angles are drawn independently of the tool's offset (as the group's own are): aiming the head
        # at the tool would let the network read the offset from its head-angle input.
        jitter = rng.uniform(-1, 1, (len(offsets) - 1, 2)) * [self.scene.head_yaw_range, self.scene.head_pitch_range]
        head_q = np.concatenate([params.head_angles[None], [self.scene.head_yaw, self.scene.head_pitch] + jitter])
        split = int(self.splits[index]) if index < len(self.splits) else SPLITS["train"]  # beyond: online groups
        return Draw(index, screw, split, params, offsets, head_q, points)

    def alignment_noise(self, index: int) -> np.ndarray:
        """Group `index`'s benchmark tip error left by teleoperation (3,) m, torso frame, never below the slot."""
        noise = stream(self.config.seed, "noise", index).normal(0, self.data_cfg.alignment_noise, 3)
        noise[2] = abs(noise[2])
        return noise

    def plan(self, index: int) -> Group:
        """Group `index`'s draws with its world's model and the tool and slot poses that follow from them."""
        d = self.draw(index)
        model = randomize.apply(self.model, d.params)
        data = mujoco.MjData(model)
        data.qpos[:] = self.home
        mujoco.mj_kinematics(model, data)
        ee_pos, ee_mat = data.site_xpos[self.ee_id], data.site_xmat[self.ee_id].reshape(3, 3)
        tip = data.site(world.TIP_SITE)
        tip_in_ee = ee_mat.T @ (tip.xpos - ee_pos)
        tool_in_ee = ee_mat.T @ tip.xmat.reshape(3, 3)
        slot_pos = data.site(world.slot_site(d.screw)).xpos.copy()
        collider = randomize.apply(self.contact_model, d.params) if self.contact_model is not None else None
        return Group(**vars(d), model=model, collider=collider, tip_in_ee=tip_in_ee, tool_in_ee=tool_in_ee,
                     slot_pos=slot_pos)

    def _directions(self, rng: np.random.Generator, screw: int, distances: np.ndarray) -> np.ndarray:
        """Unit offset directions (torso frame), one per distance (m): the upper hemisphere, or with
        `data.beside_head` the sphere down to the plate's clearance below the slot's plane (the head's
        height), so that a point never lies deeper than the plate; `_tool_clear` rejects those in the head."""
        if not self.data_cfg.beside_head:
            return sample_directions(rng, len(distances))
        depth = world.ISO1207[screw].k - self.data_cfg.beside_head_clearance
        return sample_zone_directions(rng, -np.minimum(depth / np.maximum(distances, 1e-9), 1.0))

    def _bench_targets(self, groups: list[Group]) -> tuple[np.ndarray, np.ndarray]:
        """True ee poses that put each group's tip on its slot centre (plus alignment noise), the tool
        axis along the screw axis turned by the group's misalignment. The bit spins, so its turn about
        the tool axis is free: the one closest to the home pose is taken (least wrist motion)."""
        pos, mat = [], []
        for g in groups:
            data = mujoco.MjData(g.model)
            data.qpos[:] = self.home
            mujoco.mj_kinematics(g.model, data)
            slot = data.site(world.slot_site(g.screw))
            tip_home = data.site(world.TIP_SITE).xmat.reshape(3, 3)
            axis = rotation_matrix(g.params.misalignment) @ slot.xmat.reshape(3, 3)[:, 2]
            tip_mat = minimal_rotation(tip_home[:, 2], axis) @ tip_home
            noise = self.alignment_noise(g.index)
            ee_mat = tip_mat @ g.tool_in_ee.T
            pos.append(slot.xpos + noise - ee_mat @ g.tip_in_ee)
            mat.append(ee_mat)
        return np.array(pos), np.array(mat)

    # ---- batched kinematics --------------------------------------------------------------------------
    def _solve(self, seeds: np.ndarray, pos: np.ndarray, mat: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
        """Batched IK, padded to a fixed batch `size` (one per kind of solve) so that it compiles once."""
        n, size = len(seeds), -(-size // self.ik.multiple) * self.ik.multiple  # whole shares per device
        if n > size:
            raise ValueError(f"IK batch of {n} exceeds the planned {size}")
        pad = lambda a: np.concatenate([a, np.repeat(a[-1:], size - n, 0)])  # noqa: E731
        result = self.ik.solve(pad(seeds), pad(pos), pad(mat))
        ok = (result.position_error < IK_POSITION_TOL) & (result.rotation_error < IK_ROTATION_TOL)
        return result.qpos[:n], ok[:n]

    def _ee_nominal(self, q_enc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nominal-model ee positions (N, 3) and rotations (N, 3, 3) at encoder readings (N, nq)."""
        data = mujoco.MjData(self.model)
        pos, mat = np.empty((len(q_enc), 3)), np.empty((len(q_enc), 3, 3))
        for i, q in enumerate(q_enc):
            data.qpos[:] = q
            mujoco.mj_kinematics(self.model, data)
            pos[i], mat[i] = data.site_xpos[self.ee_id], data.site_xmat[self.ee_id].reshape(3, 3)
        return pos, mat

    def _encoders(self, q_true: np.ndarray) -> np.ndarray:
        return robot.read_encoders(q_true, self.offsets, self.scene.encoder_bits)

    def groups(self, start: int, stop: int) -> list[dict[str, np.ndarray]]:
        """The samples of groups start..stop-1, planned and generated as one batch."""
        if self.device is not None:
            return self.device.groups(start, stop)
        return self.batch([self.plan(i) for i in range(start, stop)])

    def batch(self, groups: list[Group]) -> list[dict[str, np.ndarray]]:
        """IK, encoder readings, labels, visibility and images of a batch of groups."""
        # Benchmark: the true robot (teleoperated) puts the tip on the slot.
        bench_pos, bench_mat = self._bench_targets(groups)
        seeds = np.repeat(self.home[None], len(groups), 0)
        q_bench, bench_ok = self._solve_rounds(seeds, bench_pos, bench_mat, bench=True)
        enc_bench = self._encoders(q_bench)
        nom_pos, nom_mat = self._ee_nominal(enc_bench)
        for i, g in enumerate(groups):
            if not bench_ok[i]:
                raise RuntimeError(f"group {g.index}: the benchmark IK failed; the target is out of reach "
                                   "(check scene.fixture_range and the work point)")
        kept = self._place_points(groups, enc_bench, nom_pos, nom_mat)
        out = [self._record(g, rows, enc_bench[i]) for i, (g, rows) in enumerate(zip(groups, kept))]
        views = self._render(groups, [samples["q_true"] for samples in out])
        for samples, (head, torso) in zip(out, views):
            samples["images/head"], samples["images/torso"] = head, torso
        return out

    # ---- choosing each point's placement (IK rounds over the candidates) -----------------------------
    def _place_points(self, groups: list[Group], enc_bench: np.ndarray, nom_pos: np.ndarray,
                      nom_mat: np.ndarray) -> list[list[tuple[np.ndarray, np.ndarray]]]:
        """Per group, the kept samples in row order as (q_true (nq,), true tip - slot (3,) m): the benchmark if
        both views see tip and screw, then for each point its first candidate that the IK reaches and that
        passes `_accept`. The controller moves its model's ee by the candidate's offset at fixed (model)
        orientation. Candidate k of a point is solved only if candidates 0..k-1 failed (round k), so most
        points cost one IK solve instead of CANDIDATES."""
        datas = [mujoco.MjData(g.model) for g in groups]
        contact_datas = [mujoco.MjData(g.collider) if g.collider is not None else None for g in groups]
        kept: list[dict[int, tuple[np.ndarray, np.ndarray]]] = [{} for _ in groups]
        for i, g in enumerate(groups):  # row 0, the benchmark, is where the encoders already are
            q_true = self._true_joints(g, enc_bench[i], 0)
            seen = self._accept(g, datas[i], None, q_true)  # the benchmark needs no clearance check
            if seen is not None:
                kept[i][0] = q_true, seen
        pending = [(i, p) for i, g in enumerate(groups) for p in range(g.points)]
        for k in range(CANDIDATES):
            if not pending:
                break
            rows = [1 + p * CANDIDATES + k for _, p in pending]
            index = np.array([i for i, _ in pending])
            q_cmd, ok = self._solve_rounds(enc_bench[index], np.array(
                [nom_pos[i] + groups[i].offsets[r] for (i, _), r in zip(pending, rows)]), nom_mat[index])
            still = []
            for (i, p), row, q, reached in zip(pending, rows, q_cmd, ok):
                q_true = self._true_joints(groups[i], q, row)
                seen = self._accept(groups[i], datas[i], contact_datas[i], q_true) if reached else None
                if seen is None:
                    still.append((i, p))
                else:
                    kept[i][row] = q_true, seen
            pending = still
        return [[group[row] for row in sorted(group)] for group in kept]

    def _solve_rounds(self, seeds: np.ndarray, pos: np.ndarray, mat: np.ndarray,
                      bench: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Batched IK of any number of targets (a batch's benchmarks, or a round of candidates) in chunks of
        fixed sizes, each compiled once: `data.ik_batch` rows, or, where that is 0 (the first layout, kept
        for the datasets made with it), `data.batch_groups` for the benchmarks and, for the candidates, one
        for every point of a batch (round 0) or a quarter of that (later rounds)."""
        full = self.data_cfg.batch_groups * self.data_cfg.points_max
        if self.data_cfg.ik_batch:
            size = self.data_cfg.ik_batch
        elif bench:
            size = self.data_cfg.batch_groups
        else:
            size = full if len(seeds) > full // 4 else max(1, full // 4)
        parts = [self._solve(seeds[a:a + size], pos[a:a + size], mat[a:a + size], size)
                 for a in range(0, len(seeds), size)]
        return np.concatenate([q for q, _ in parts]), np.concatenate([ok for _, ok in parts])

    def _true_joints(self, g: Group, q_enc: np.ndarray, row: int) -> np.ndarray:
        """The true joints (nq,) when the encoders read `q_enc` and the head is turned as row `row` wants."""
        q_true = q_enc + self.offsets
        q_true[self.head_adr] = g.head_q[row]
        return q_true

    def _accept(self, g: Group, data: mujoco.MjData, contact_data: mujoco.MjData | None,
                q_true: np.ndarray) -> np.ndarray | None:
        """The true tip-to-slot offset (3,) m if both views see tip and slot at `q_true` (and, given
        `contact_data` of `g.collider`, the tool is clear of the screw and fixture), else None."""
        data.qpos[:] = q_true
        mujoco.mj_kinematics(g.model, data)
        mujoco.mj_camlight(g.model, data)
        tip = data.site(world.TIP_SITE).xpos.copy()
        slot = data.site(world.slot_site(g.screw)).xpos.copy()
        if not placement.in_views(g.model, data, (tip, slot), self.scene.image_scale):
            return None
        if contact_data is not None and not self._tool_clear(g.collider, contact_data, q_true):
            return None
        return tip - slot

    # ---- recording (CPU, per group) ----------------------------------------------------------------
    def _record(self, g: Group, rows: list[tuple[np.ndarray, np.ndarray]], enc_bench: np.ndarray) -> dict:
        """One group's samples from its kept rows (q_true, true offset): encoder readings and labels."""
        q_true = np.array([q for q, _ in rows]).reshape(-1, self.model.nq)
        true_offset = np.array([t for _, t in rows]).reshape(-1, 3)
        enc = self._encoders(q_true)
        label = self._ee_nominal(enc)[0] - self._ee_nominal(enc_bench[None])[0]
        n = len(rows)
        return {"head_angles": enc[:, self.head_adr],
                "q_arm": enc[:, self.arm_adr], "q_arm_bench": np.repeat(enc_bench[None, self.arm_adr], n, 0),
                "label": label, "true_offset": true_offset, "group": np.full(n, g.index),
                "screw": np.full(n, g.screw), "split": np.full(n, g.split), "q_true": q_true}

    @staticmethod
    def _tool_clear(collider: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray) -> bool:
        """True unless the bit or blade would be inside the screw, the fixture or the bench at joints `q`
        (checked only with `data.beside_head`: on the upper hemisphere the tool stays above the head)."""
        data.qpos[:] = q
        mujoco.mj_kinematics(collider, data)
        mujoco.mj_collision(collider, data)
        return not np.any(data.contact.dist[:data.ncon] < 0)

    def _render(self, groups: list[Group], q_trues: list[np.ndarray]) -> list[tuple[np.ndarray, np.ndarray]]:
        """Head and torso views (N, H, W, 3) of each group's world at its true joints (N, nq), with sensor
        effects (drawn per group in row order, so both renderers see the same noise)."""
        clean = self._render_classic(groups, q_trues) if isinstance(self.renderer, render.ClassicRenderer) \
            else self._render_warp(groups, q_trues)
        views = []
        for g, group_views in zip(groups, clean):
            rng = stream(self.config.seed, "noise", g.index, 1)
            noisy = {cam: [] for cam in world.CAMERAS}
            for row in range(len(group_views["head"])):
                for cam in world.CAMERAS:
                    noisy[cam].append(render.sensor_effects(group_views[cam][row], rng, self.scene.camera_noise_std,
                                                            g.params.exposure, self.scene.camera_noise_sampler))
            views.append((np.array(noisy["head"]), np.array(noisy["torso"])))
        return views

    def _render_classic(self, groups: list[Group], q_trues: list[np.ndarray]) -> list[dict[str, np.ndarray]]:
        """Clean views {camera: (N, H, W, 3)} per group, one OpenGL render per camera and row."""
        out = []
        data = mujoco.MjData(self.render_model)
        for g, q_true in zip(groups, q_trues):
            for name in randomize.FIELDS:  # the group's world, in the renderer's model
                getattr(self.render_model, name)[:] = getattr(g.model, name)
            views = {cam: [] for cam in world.CAMERAS}
            for q in q_true:
                data.qpos[:] = q
                for cam in world.CAMERAS:
                    views[cam].append(self.renderer.render(data, cam))
            out.append({cam: np.array(v) for cam, v in views.items()})
        return out

    def _render_warp(self, groups: list[Group], q_trues: list[np.ndarray]) -> list[dict[str, np.ndarray]]:
        """Clean views {camera: (N, H, W, 3)} per group from batched Warp renders of all rows of all groups
        (chunks of `data.render_batch` worlds, the last padded with copies of its first row)."""
        per_group = [randomize.batch_fields(self.render_model, [g.params]) for g in groups]
        rows = np.concatenate(q_trues)
        owner = np.concatenate([np.full(len(q), i) for i, q in enumerate(q_trues)])
        size = self.renderer.batch_size
        views = {cam: [] for cam in world.CAMERAS}
        for start in range(0, len(rows), size):
            chunk = np.arange(start, min(start + size, len(rows)))
            padded = np.concatenate([chunk, np.full(size - len(chunk), chunk[0])])
            fields = {name: np.concatenate([per_group[owner[r]][name] for r in padded]) for name in randomize.FIELDS}
            rendered = self.renderer.render(rows[padded], fields)
            for cam in world.CAMERAS:
                views[cam].append(rendered[cam][:len(chunk)])
        stacked = {cam: np.concatenate(v) for cam, v in views.items()}
        bounds = np.cumsum([0, *[len(q) for q in q_trues]])
        return [{cam: stacked[cam][a:b] for cam in world.CAMERAS} for a, b in zip(bounds, bounds[1:])]

    def attrs(self) -> dict:
        return {"config_yaml": to_yaml(self.config), "seed": self.config.seed,
                "provenance_json": json.dumps(provenance()), "nominal_mjcf": self.world.kinematics_xml,
                "ee_frame": world.EE_SITE, "groups_total": self.data_cfg.groups,
                "preprocessing": f"resize {cameras.RESIZED} * {self.scene.image_scale}, central crop "
                                 f"{cameras.CROP} * {self.scene.image_scale} (opencv), renderer "
                                 f"{self.data_cfg.renderer}"}


def rotation_matrix(rotvec: np.ndarray) -> np.ndarray:
    """3x3 rotation of rotation vector `rotvec` (rad)."""
    angle = float(np.linalg.norm(rotvec))
    quat, mat = np.zeros(4), np.zeros(9)
    mujoco.mju_axisAngle2Quat(quat, rotvec / angle if angle > 0 else np.array([1.0, 0, 0]), angle)
    mujoco.mju_quat2Mat(mat, quat)
    return mat.reshape(3, 3)


def minimal_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector `a` onto unit vector `b`."""
    cross = np.cross(a, b)
    return rotation_matrix(cross / max(np.linalg.norm(cross), 1e-12) * np.arctan2(np.linalg.norm(cross), a @ b))


def generate(config: Config, path: str | pathlib.Path, resume: bool = False, progress: bool = True) -> pathlib.Path:
    """Write the dataset of `config` to `path` (atomically; `resume` continues a `.partial` file).

    Groups are generated in batches of `data.batch_groups`, by this process or (`data.workers` > 1) by
    that many worker processes, each with its own generator; batches are written in order either way, and
    each batch is a pure function of the seed and its group indices, so the file does not depend on the
    number of workers."""
    gen = Generator(config)
    writer = DatasetWriter(path, gen.height, gen.width, gen.attrs(), resume=resume,
                           image_compression=config.data.image_compression)
    total, size = config.data.groups, config.data.batch_groups
    spans = [(a, min(total, a + size)) for a in range(writer.groups_done, total, size)]
    try:
        with tqdm(total=total, initial=writer.groups_done, unit="group", desc="generate",
                  disable=not progress) as bar:
            for samples in _batches(gen, config, spans):
                writer.append_group(samples)
                bar.update(1)
                bar.set_postfix(samples=writer.file["label"].shape[0])
        return writer.finish()
    finally:
        writer.close()
        gen.renderer.close()


def _batches(gen: Generator, config: Config, spans: list[tuple[int, int]]) -> Iterator[dict[str, np.ndarray]]:
    """The groups of every span [start, stop), in order: made here, or by `data.workers` processes."""
    workers = min(config.data.workers, len(spans))
    if workers <= 1:
        for span in spans:
            yield from gen.groups(*span)
        return
    context = multiprocessing.get_context("spawn")  # a fresh interpreter: no forked JAX or OpenGL state
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker, initargs=(config,)) as pool:
        queue = collections.deque()
        for span in spans:
            queue.append(pool.submit(_worker_batch, span))
            if len(queue) > 2 * workers:  # a bounded number of batches in flight (their images are large)
                yield from queue.popleft().result()
        while queue:
            yield from queue.popleft().result()


_WORKER: Generator | None = None  # the generator of a worker process


def _start_worker(config: Config) -> None:
    from research.env import configure

    configure()
    global _WORKER
    _WORKER = Generator(config)


def _worker_batch(span: tuple[int, int]) -> list[dict[str, np.ndarray]]:
    return _WORKER.groups(*span)

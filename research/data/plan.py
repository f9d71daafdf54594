"""The plan of a dataset's measurement groups (paper Sec. II-D): the draws, the constants and every rule.

Two executors carry the plan out: `research.data.host` (numpy and CPU MuJoCo, `data.pipeline: host`) and
`research.data.device` (jitted JAX on MJX, `data.pipeline: device`); `research.data.generate` picks one
and writes the file. Each executor only executes: what a group is, which points it keeps and what a sample
records is decided here, in functions that take numpy or jax arrays alike.

A group: randomise the scene (screw, fixture placement, grasp, tool-to-screw misalignment, lighting,
materials, head angles); put the true tool tip on the slot centre (what teleoperation leaves, up to
`data.alignment_noise`) and record the benchmark; then move the end effector, at the benchmark's orientation
*as the controller's model sees it*, by random offsets, and turn the head at random; keep a point only if
tip and slot are in both views (and, with `data.beside_head`, the tool clear of the screw and the fixture).
Each point is recorded as the encoders read it.

Label of a point: `p_ee(q_enc) - p_ee(q_enc_bench)` with the controller's nominal model (the MuJoCo model
without calibration offsets) at the encoder readings: never the simulator's truth. The truth (tip minus
slot centre, torso frame) is stored beside it as `true_offset`. The true robot is the nominal kinematics at
`q_true = q_enc + offsets` (joint zero-point errors), so one batched IK serves both the true benchmark and
the commanded points.

An executor's steps, each with its rule here:
1. `Plan.draw(index)`: the group's random draws, a pure function of the seed and the group's index.
2. The benchmark: the group's frames at the home pose give `bench_target`; IK in calls of `ik_call_size`,
   judged by `reached` (`check_benchmarks` stops the job if one is out of reach); encoder readings
   (`Plan.encoders`) and the nominal ee pose there.
3. `candidate_rounds`: a point's candidate is the nominal ee moved by its offset at the nominal orientation,
   solved by IK from the benchmark's readings; at `Plan.true_joints` it is kept if `reached` and both views
   see tip and slot (`research.sim.cameras.in_view`, margin `placement.VIEW_MARGIN`) and, with
   `data.beside_head` or visited points (`data.visited`), `ToolClearance` finds the tool clear (a CPU contact
   query, in both executors).
4. `kept_rows`: the samples, group-major; `Plan.readings` and `group_columns` their arrays; images with
   exposure and camera noise (`research.sim.render.exposed`); `per_group` splits a batch into its groups.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from research.arrays import namespace
from research.data.batched_ik import BatchedIK
from research.data.config import DataConfig
from research.data.schema import SPLITS
from research.data import visited
from research.data.distances import (assign_splits, sample_bands, sample_directions, sample_in_bands,
                                     sample_zone_directions)
from research.seeding import stream
from research.sim import cameras, placement, randomize, render, robot, world
from research.sim.config import SceneConfig

IK_POSITION_TOL = 2e-5  # m; a point's label is computed from where it really went, so this is loose
IK_ROTATION_TOL = 2e-4  # rad
IK_ITERATIONS = 25  # damped least squares steps; >99% of points converge, rejects are replaced
CANDIDATES = 8  # placements drawn per data point, in its band; the first reachable, visible (clear) one is kept


_SHARED_IK: dict[tuple, BatchedIK] = {}  # Plan.batched_ik's, by (scene, Jacobian)


@dataclass
class Draw:
    """One measurement group's random draws, before any model: its world and where its points should go."""

    index: int
    screw: int
    split: int  # 0 train, 1 val, 2 test; a group beyond `data.groups` (an online source's) is a training group
    params: randomize.GroupParams
    alignment: np.ndarray  # (3,) the benchmark tip's error left by teleoperation, m, torso frame (z >= 0)
    offsets: np.ndarray  # (1 + P*K, 3) ee displacements from the benchmark, m: row 0 the benchmark (zero),
    #                      then K = CANDIDATES candidates for each of the P data points (same band), in point order
    head_q: np.ndarray  # (1 + P*K, 2) true head yaw, pitch of each row, rad
    points: int  # data points wanted (besides the benchmark)


class Plan:
    """The nominal world, the robot instance and the home pose of one dataset (scene, data, seed), and the
    per-group rules that need them."""

    def __init__(self, scene: SceneConfig, data: DataConfig, seed: int):
        self.scene, self.data, self.seed = scene, data, seed
        self.world = world.build(scene)
        self.model = self.world.model
        self.offsets = randomize.sample_robot(scene, stream(seed, "scene")).joint_offsets  # (nq,) rad
        self.head_adr = np.array([self.model.joint(j).qposadr[0] for j in world.HEAD_JOINTS])
        self.arm_adr = np.array([self.model.joint(j).qposadr[0] for j in world.ARM_JOINTS])
        self._is_head = np.isin(np.arange(self.model.nq), self.head_adr)
        self._head_column = np.zeros(self.model.nq, int)  # which head angle each head joint takes
        self._head_column[self.head_adr] = np.arange(len(self.head_adr))
        self.width, self.height = cameras.crop_size(scene.image_scale)
        self.home = self._home_pose()
        self.splits = assign_splits(data, stream(seed, "data"), data.groups)
        # The groups the file holds, in order: those of the splits `data.splits` names.
        self.file_groups = np.flatnonzero(np.isin(self.splits, [SPLITS[name] for name in data.splits]))
        self.visited = visited.load(data.visited, scene.screws, data.max_distance) if data.visited_fraction else None

    def _home_pose(self) -> np.ndarray:
        """Nominal qpos (nq,) with the tool tip 3 cm over the first screw, tool along the screw axis."""
        data = mujoco.MjData(self.model)
        data.qpos[self.head_adr] = self.scene.head_yaw, self.scene.head_pitch
        target = placement.tool_target(self.model, data, self.scene.screws[0], offset=(0, 0, 0.03))
        result = placement.solve_ik(self.model, data, world.TIP_SITE, *target)
        if not result.converged():
            raise RuntimeError(f"cannot place the tool over the work point (IK error {result.position_error:.2e} m)")
        return data.qpos.copy()

    # ---- the draws -------------------------------------------------------------------------------------
    def draw(self, index: int) -> Draw:
        """Group `index`'s random draws (its world, its points' offsets and head angles): no model needed."""
        rng = stream(self.seed, "data", index)
        screw = self.scene.screws[index % len(self.scene.screws)]
        params = randomize.sample_group(self.scene, rng, screw)
        points = int(rng.integers(self.data.points_min, self.data.points_max + 1))
        bands = np.repeat(sample_bands(self.data, rng, points), CANDIDATES)
        distances = sample_in_bands(self.data, rng, bands)
        offsets = distances[:, None] * self._directions(rng, screw, distances)
        offsets = np.concatenate([np.zeros((1, 3)), offsets])
        if self.visited is not None:
            offsets = self._visited_candidates(index, screw, offsets)
        # Head angles are drawn independently of the tool's offset (as the group's own are): aiming the head
        # at the tool would let the network read the offset from its head-angle input.
        jitter = rng.uniform(-1, 1, (len(offsets) - 1, 2)) * [self.scene.head_yaw_range, self.scene.head_pitch_range]
        head_q = np.concatenate([params.head_angles[None], [self.scene.head_yaw, self.scene.head_pitch] + jitter])
        split = int(self.splits[index]) if index < len(self.splits) else 0
        return Draw(index, screw, split, params, self._alignment(index), offsets, head_q, points)

    def _directions(self, rng: np.random.Generator, screw: int, distances: np.ndarray) -> np.ndarray:
        """Unit offset directions (torso frame), one per distance (m): the upper hemisphere, or with
        `data.beside_head` the sphere down to the plate's clearance below the slot's plane (the head's
        height), so that a point never lies deeper than the plate (the host executor rejects those in the head)."""
        if not self.data.beside_head:
            return sample_directions(rng, len(distances))
        depth = world.ISO1207[screw].k - self.data.beside_head_clearance
        return sample_zone_directions(rng, -np.minimum(depth / np.maximum(distances, 1e-9), 1.0))

    def _visited_candidates(self, index: int, screw: int, offsets: np.ndarray) -> np.ndarray:
        """`offsets` (1 + P*K, 3) m with every candidate of a `data.visited_fraction` share of the points replaced
        by true offsets the closed loop visited around this screw size (drawn with replacement; from their own
        stream, so the other points' draws are those of the same dataset without visited points)."""
        rng = stream(self.seed, "visited", index)
        chosen = np.flatnonzero(rng.random((len(offsets) - 1) // CANDIDATES) < self.data.visited_fraction)
        rows = 1 + (chosen[:, None] * CANDIDATES + np.arange(CANDIDATES)).ravel()
        table = self.visited[screw]
        offsets = offsets.copy()
        offsets[rows] = table[rng.integers(len(table), size=len(rows))]
        return offsets

    def _alignment(self, index: int) -> np.ndarray:
        """Group `index`'s benchmark tip error left by teleoperation (3,) m, torso frame, never below the slot."""
        noise = stream(self.seed, "noise", index).normal(0, self.data.alignment_noise, 3)
        noise[2] = abs(noise[2])
        return noise

    def noise_seed(self, index: int) -> int:
        """The seed of group `index`'s camera noise (each executor draws it with its own generator)."""
        return int(stream(self.seed, "noise", index, 1).integers(2**31))

    # ---- what the executors build from it ------------------------------------------------------------
    def group_model(self, draw: Draw) -> mujoco.MjModel:
        """The nominal model with group `draw`'s world (its randomised fields) applied."""
        return randomize.apply(self.model, draw.params)

    def tool_clearance(self) -> ToolClearance | None:
        """The tool clearance check of `data.beside_head` and of visited points (None without either: on the
        upper hemisphere the tool stays above the head)."""
        return ToolClearance(self.scene) if self.data.beside_head or self.data.visited_fraction else None

    def batched_ik(self) -> BatchedIK:
        """The IK that places the ee site with the arm joints (`data.ik_jacobian`, IK_ITERATIONS steps), built once
        per process for each scene and Jacobian: it holds nothing but the nominal world and its traced programs,
        so every later plan of the same world (a sweep's or a test session's datasets) reuses them."""
        key = (repr(self.scene), self.data.ik_jacobian)  # the dataclass repr: every scene entry's value
        if key not in _SHARED_IK:
            _SHARED_IK[key] = BatchedIK(self.model, world.EE_SITE, world.ARM_JOINTS, iterations=IK_ITERATIONS,
                                        jacobian=self.data.ik_jacobian)
        return _SHARED_IK[key]

    def ik_call_size(self, multiple: int = 1) -> int:
        """Targets per IK call: `data.ik_batch`, rounded up to a multiple of `multiple` (the devices an IK
        call is split over)."""
        return -(-self.data.ik_batch // multiple) * multiple

    def renderer(self) -> render.ClassicRenderer | render.WarpRenderer:
        """The renderer `data.renderer` names, on its own copy of the world (one group's); the executor sets
        the `randomize.FIELDS` of each group it renders."""
        model = randomize.apply(self.model, randomize.sample_group(self.scene, stream(self.seed, "scene", 1),
                                                                   self.scene.screws[0]))
        if self.data.renderer == "classic":
            return render.ClassicRenderer(model)
        return render.WarpRenderer(model, self.data.render_batch)

    # ---- per-sample rules (numpy or jax arrays) ---------------------------------------------------------
    def encoders(self, q_true):
        """The controller's readings (..., nq) of true joints `q_true` (..., nq), rad."""
        return robot.read_encoders(q_true, self.offsets, self.scene.encoder_bits)

    def true_joints(self, q_controller, head):
        """The true joints (..., nq) when the controller's angles are `q_controller` (..., nq) and the head is
        turned to the true angles `head` (..., 2) rad (a row's draw)."""
        xp = namespace(q_controller, head)
        return xp.where(self._is_head, head[..., self._head_column], q_controller + self.offsets)

    def readings(self, q_true, enc_bench, nom_bench, nominal_position: Callable) -> dict:
        """What the controller records of N samples at true joints `q_true` (N, nq) whose benchmarks read
        `enc_bench` (N, nq) with nominal ee position `nom_bench` (N, 3) m: head_angles, q_arm, q_arm_bench
        (rad) and the label (the nominal ee at the readings minus the benchmark's, m, torso frame).
        `nominal_position` maps readings (N, nq) to nominal ee positions (N, 3) (the executor's kinematics)."""
        enc = self.encoders(q_true)
        return {"head_angles": enc[:, self.head_adr], "q_arm": enc[:, self.arm_adr],
                "q_arm_bench": enc_bench[:, self.arm_adr], "label": nominal_position(enc) - nom_bench}


class ToolClearance:
    """`data.beside_head`'s rule that a point's tool is clear: the bit and blade not inside the screw, the fixture
    or the bench at the point's true joints. A MuJoCo contact query on the group's world with the tool's
    contacts on (the plan's model, which the IK and renderers use, has none); it takes microseconds on the CPU,
    so both executors run it there, on the candidates their views kept."""

    def __init__(self, scene: SceneConfig):
        self.model = world.build(scene, tool_contacts=True).model

    def for_group(self, draw: Draw) -> Callable[[np.ndarray], bool]:
        """The check of group `draw`'s world: true joints (nq,) rad -> whether the tool is clear."""
        model = randomize.apply(self.model, draw.params)
        data = mujoco.MjData(model)

        def clear(q_true: np.ndarray) -> bool:
            data.qpos[:] = q_true
            mujoco.mj_kinematics(model, data)
            mujoco.mj_collision(model, data)
            return not np.any(data.contact.dist[:data.ncon] < 0)

        return clear


def rotation_matrix(rotvec):
    """3x3 rotation of rotation vector `rotvec` (3,) rad, Rodrigues' formula."""
    xp = namespace(rotvec)
    angle = xp.linalg.norm(rotvec)
    axis = rotvec / xp.maximum(angle, 1e-12)
    k = xp.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return xp.eye(3) + xp.sin(angle) * k + (1 - xp.cos(angle)) * (k @ k)


def minimal_rotation(a, b):
    """The smallest rotation (3, 3) taking unit vector `a` onto unit vector `b`."""
    xp = namespace(a, b)
    cross = xp.cross(a, b)
    norm = xp.linalg.norm(cross)
    return rotation_matrix(cross / xp.maximum(norm, 1e-12) * xp.arctan2(norm, a @ b))


def bench_target(ee_pos, ee_mat, tip_pos, tip_mat, slot_pos, slot_mat, misalignment, alignment):
    """The true ee pose (position (3,) m, rotation (3, 3)) of a group's benchmark, from its frames at the home
    pose (ee, tool tip and slot site: positions (3,), rotations (3, 3), torso frame): the tip on the slot
    centre plus `alignment` (3,) m, the tool axis along the screw axis turned by rotation vector
    `misalignment` (3,) rad. The bit spins, so its turn about the tool axis is free: the one closest to the
    home pose is taken (least wrist motion)."""
    tip_in_ee = ee_mat.T @ (tip_pos - ee_pos)  # the grasp
    tool_in_ee = ee_mat.T @ tip_mat
    axis = rotation_matrix(misalignment) @ slot_mat[:, 2]
    target_mat = minimal_rotation(tip_mat[:, 2], axis) @ tip_mat @ tool_in_ee.T
    return slot_pos + alignment - target_mat @ tip_in_ee, target_mat


def reached(position_error, rotation_error):
    """Whether IK solutions count as reaching their targets (errors in m and rad, any shape)."""
    return (position_error < IK_POSITION_TOL) & (rotation_error < IK_ROTATION_TOL)


def check_benchmarks(draws: Sequence[Draw], ok: np.ndarray) -> None:
    """Stop the job, naming the groups, if the IK did not reach every benchmark (`ok`, one per draw)."""
    failed = [d.index for d, good in zip(draws, np.asarray(ok)) if not good]
    if failed:
        raise RuntimeError(f"groups {failed}: the benchmark IK failed; the target is out of reach "
                           "(check scene.fixture_range and the work point)")


def candidate_rounds(points: Sequence[int], attempt: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """Each data point's placement, by rounds: round k tries candidate k of every point still without one, so
    most points cost one IK solve instead of CANDIDATES. `points` is the number of data points of each group of
    the batch; `attempt(pending, rows)` tries the candidates at draw rows `rows` (n,) (`Draw.offsets`,
    `Draw.head_q`) of points `pending` (n, 2) (group in the batch, point) and returns for each a handle >= 0
    under which the executor keeps its result, or -1 if it is rejected. Returns the handles (groups,
    max(points)): -1 where no candidate placed the point or the group has no such point."""
    points = np.asarray(points)
    pending = np.argwhere(np.arange(points.max(initial=0))[None, :] < points[:, None])  # group-major
    chosen = np.full((len(points), points.max(initial=0)), -1)
    for k in range(CANDIDATES):
        if not len(pending):
            break
        handles = np.asarray(attempt(pending, 1 + pending[:, 1] * CANDIDATES + k))
        kept = handles >= 0
        chosen[pending[kept, 0], pending[kept, 1]] = handles[kept]
        pending = pending[~kept]
    return chosen


def kept_rows(draws: Sequence[Draw], bench: np.ndarray, chosen: np.ndarray) -> tuple[np.ndarray, ...]:
    """A batch's samples, group-major and in row order within a group: the benchmark if both views see it
    (`bench`: its handle, or -1, per group), then each placed point in point order (`chosen`, from
    `candidate_rounds`). Returns per sample its group in the batch, its point id (0 the benchmark, 1 + p
    data point p) and its handle. Stops the job if the batch keeps nothing (no view sees its screws)."""
    table = np.concatenate([np.asarray(bench)[:, None], chosen], axis=1)
    keep = table >= 0
    if not keep.any():
        raise RuntimeError(f"groups {draws[0].index}..{draws[-1].index}: no benchmark or point is seen by both "
                           "cameras (check the cameras and scene.head_yaw, scene.head_pitch)")
    owner, point_id = np.nonzero(keep)
    return owner, point_id, table[keep]


def group_columns(draws: Sequence[Draw], owner: np.ndarray) -> dict[str, np.ndarray]:
    """The per-group arrays of samples whose groups in the batch are `owner` (N,): group, screw, split."""
    return {name: np.array([getattr(d, attr) for d in draws])[owner]
            for name, attr in (("group", "index"), ("screw", "screw"), ("split", "split"))}


def per_group(arrays: dict, sizes: Sequence[int]) -> list[dict]:
    """A batch's sample arrays (group-major) cut into its groups, `sizes` samples each."""
    bounds = np.cumsum([0, *sizes])
    return [{name: value[a:b] for name, value in arrays.items()} for a, b in zip(bounds, bounds[1:])]


def chunks(count: int, size: int) -> list[tuple[np.ndarray, int]]:
    """Rows 0..count-1 in calls of exactly `size` rows (one compiled size): per call its row indices, the last
    call padded with copies of its last row, and how many of them are real."""
    return [(pad_rows(np.arange(a, min(count, a + size)), size), min(size, count - a)) for a in range(0, count, size)]


def pad_rows(a: np.ndarray, rows: int) -> np.ndarray:
    """`a` with copies of its last row appended up to `rows` rows."""
    return np.concatenate([a, np.repeat(a[-1:], rows - len(a), 0)])

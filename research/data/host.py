"""The host executor of the measurement-group plan (`data.pipeline: host`): CPU MuJoCo and numpy.

Per batch of groups: each group's world as a CPU model; the benchmarks' and the candidates' IK batched in
JAX (`research.data.batched_ik`, on the default devices); each candidate checked on its group's model (both
views, and with `data.beside_head` a contact query for the tool's clearance); labels from the nominal
model; the images from the classic (OpenGL) or the Warp renderer (`data.renderer`), then exposure and camera
noise drawn per group from its noise seed, head camera then torso camera. The rules are
`research.data.plan`'s.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from research.data import plan as rules
from research.data.plan import Draw, Plan
from research.sim import fovea, placement, randomize, render, world


@dataclass
class _World:
    """One group's world on the CPU: its model with a scratch MjData, its target screw's slot site, and its
    tool clearance check (`plan.ToolClearance.for_group`, for `data.beside_head`), else None."""

    model: mujoco.MjModel
    data: mujoco.MjData
    slot: str
    tool_clear: Callable[[np.ndarray], bool] | None


class HostExecutor:
    """Generates batches of groups of one `Plan` on the CPU (the IK on the default JAX devices)."""

    def __init__(self, plan: Plan):
        self.plan = plan
        self.ik = plan.batched_ik()
        self.ik_size = plan.ik_call_size(self.ik.multiple)  # whole shares of the devices the IK is split over
        self.renderer = plan.renderer()
        self.clearance = plan.tool_clearance()
        self.ee_id = plan.model.site(world.EE_SITE).id
        self.locator = fovea.Locator(plan.scene) if plan.scene.fovea.size else None
        self.windows: fovea.WarpWindows | None = None  # the Warp renderer's fovea windows, made on first use

    def close(self) -> None:
        self.renderer.close()

    def groups(self, start: int, stop: int) -> list[dict[str, np.ndarray]]:
        """The samples of groups start..stop-1 (`groups_at`)."""
        return self.groups_at(range(start, stop))

    def groups_at(self, indices: Sequence[int]) -> list[dict[str, np.ndarray]]:
        """The samples of the groups `indices` (one dict of arrays per group, the schema's names plus
        'q_true'), generated as one batch."""
        plan = self.plan
        draws = [plan.draw(i) for i in indices]
        worlds = [self._world(d) for d in draws]
        # Benchmark: the true robot (teleoperated) puts the tip on the slot.
        targets = [rules.bench_target(*self._home_frames(w), d.params.misalignment, d.alignment)
                   for w, d in zip(worlds, draws)]
        q_bench, ok = self._solve(np.repeat(plan.home[None], len(draws), 0), np.array([p for p, _ in targets]),
                                  np.array([m for _, m in targets]))
        rules.check_benchmarks(draws, ok)
        enc_bench = plan.encoders(q_bench)
        nom_pos, nom_mat = self._ee_nominal(enc_bench)
        placed: list[tuple[np.ndarray, np.ndarray]] = []  # (q_true, true offset) of each kept row; handles index it
        bench = [self._keep(placed, w, plan.true_joints(enc_bench[i], d.head_q[0]), clearance=False)
                 for i, (w, d) in enumerate(zip(worlds, draws))]

        def attempt(pending: np.ndarray, rows: np.ndarray) -> np.ndarray:
            g = pending[:, 0]
            offsets = np.array([draws[i].offsets[r] for i, r in zip(g, rows)])
            q_cmd, ok = self._solve(enc_bench[g], nom_pos[g] + offsets, nom_mat[g])
            return np.array([self._keep(placed, worlds[i], plan.true_joints(q, draws[i].head_q[r])) if good else -1
                             for i, r, q, good in zip(g, rows, q_cmd, ok)])

        chosen = rules.candidate_rounds([d.points for d in draws], attempt)
        owner, _, source = rules.kept_rows(draws, np.array(bench), chosen)
        q_true = np.array([placed[s][0] for s in source])
        samples = {**plan.readings(q_true, enc_bench[owner], nom_pos[owner], lambda q: self._ee_nominal(q)[0]),
                   "true_offset": np.array([placed[s][1] for s in source]), "q_true": q_true,
                   **rules.group_columns(draws, owner)}
        sizes = np.bincount(owner, minlength=len(draws))
        if self.locator is not None:
            samples["fovea_origin"] = self.locator.origins(samples["q_arm"], samples["head_angles"])
            samples["fovea_centre"] = fovea.centre_feature(samples["fovea_origin"], plan.scene)
        samples.update(self._images(draws, worlds, q_true, sizes, samples.get("fovea_origin")))
        return rules.per_group(samples, sizes)

    # ---- one group's world on the CPU -----------------------------------------------------------------------
    def _world(self, draw: Draw) -> _World:
        model = self.plan.group_model(draw)
        return _World(model, mujoco.MjData(model), world.slot_site(draw.screw),
                      self.clearance.for_group(draw) if self.clearance is not None else None)

    def _home_frames(self, w: _World) -> list[np.ndarray]:
        """Positions (3,) m and rotations (3, 3) of the ee, the tool tip and the slot site at the home pose,
        torso frame, in that order."""
        w.data.qpos[:] = self.plan.home
        mujoco.mj_kinematics(w.model, w.data)
        frames = []
        for site in (world.EE_SITE, world.TIP_SITE, w.slot):
            frames += [w.data.site(site).xpos.copy(), w.data.site(site).xmat.reshape(3, 3).copy()]
        return frames

    def _keep(self, placed: list, w: _World, q_true: np.ndarray, clearance: bool = True) -> int:
        """Append (q_true, true tip - slot (3,) m) to `placed` and return its index if both views see tip and
        slot at true joints `q_true` (and, given `clearance` and a contact model, the tool is clear of the
        screw and fixture); else -1."""
        w.data.qpos[:] = q_true
        mujoco.mj_kinematics(w.model, w.data)
        mujoco.mj_camlight(w.model, w.data)
        tip, slot = w.data.site(world.TIP_SITE).xpos.copy(), w.data.site(w.slot).xpos.copy()
        if not placement.in_views(w.model, w.data, (tip, slot), self.plan.scene.image_scale):
            return -1
        if clearance and w.tool_clear is not None and not w.tool_clear(q_true):
            return -1
        placed.append((q_true, tip - slot))
        return len(placed) - 1

    # ---- batched kinematics --------------------------------------------------------------------------------
    def _solve(self, seeds: np.ndarray, pos: np.ndarray, mat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joints (N, nq) and whether each reached its target, for IK seeds (N, nq) and ee targets: positions
        (N, 3) m, rotations (N, 3, 3); in calls of `ik_size` targets."""
        q, ok = np.empty_like(seeds), np.empty(len(seeds), bool)
        for rows, n in rules.chunks(len(seeds), self.ik_size):
            result = self.ik.solve(seeds[rows], pos[rows], mat[rows])
            q[rows[:n]] = result.qpos[:n]
            ok[rows[:n]] = rules.reached(result.position_error, result.rotation_error)[:n]
        return q, ok

    def _ee_nominal(self, q_enc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Nominal-model ee positions (N, 3) and rotations (N, 3, 3) at encoder readings (N, nq)."""
        model = self.plan.model
        data = mujoco.MjData(model)
        pos, mat = np.empty((len(q_enc), 3)), np.empty((len(q_enc), 3, 3))
        for i, q in enumerate(q_enc):
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            pos[i], mat[i] = data.site_xpos[self.ee_id], data.site_xmat[self.ee_id].reshape(3, 3)
        return pos, mat

    # ---- images ---------------------------------------------------------------------------------------------
    def _images(self, draws: list[Draw], worlds: list[_World], q_true: np.ndarray, sizes: np.ndarray,
                origins: np.ndarray | None) -> dict[str, np.ndarray]:
        """Head and torso views {'images/<camera>': (N, H, W, 3)} of the samples at true joints `q_true` (N,
        nq), group-major with `sizes` samples per group, with each group's exposure and camera noise; with fovea
        window `origins` (N, 4) also the windows {'fovea/<camera>': (N, S, S, 3)}, their noise drawn after the
        views'."""
        clean = self._render_classic(worlds, q_true, sizes, origins) \
            if isinstance(self.renderer, render.ClassicRenderer) else self._render_warp(draws, q_true, sizes, origins)
        bounds = np.cumsum([0, *sizes])
        out = {name: np.empty_like(views) for name, views in clean.items()}
        for d, a, b in zip(draws, bounds, bounds[1:]):
            rng = np.random.default_rng(self.plan.noise_seed(d.index))
            for name in out:  # the views, then the fovea windows
                out[name][a:b] = render.sensor_effects(clean[name][a:b], rng, self.plan.scene.camera_noise_std,
                                                       d.params.exposure)
        return out

    def _render_classic(self, worlds: list[_World], q_true: np.ndarray, sizes: np.ndarray,
                        origins: np.ndarray | None) -> dict[str, np.ndarray]:
        """Clean views {'images/<camera>': (N, H, W, 3)}, one OpenGL render per camera and sample, and with fovea
        window `origins` (N, 4) the windows {'fovea/<camera>': (N, S, S, 3)}."""
        model = self.renderer.model
        data = mujoco.MjData(model)
        names = [f"images/{cam}" for cam in world.CAMERAS] + \
            ([f"fovea/{cam}" for cam in world.CAMERAS] if origins is not None else [])
        views = {name: [] for name in names}
        row = 0
        for w, q_group in zip(worlds, np.split(q_true, np.cumsum(sizes)[:-1])):
            for name in randomize.FIELDS:  # the group's world, in the renderer's model
                getattr(model, name)[:] = getattr(w.model, name)
            for q in q_group:
                data.qpos[:] = q
                for c, cam in enumerate(world.CAMERAS):
                    views[f"images/{cam}"].append(self.renderer.render(data, cam))
                    if origins is not None:
                        k = fovea.window_intrinsics(self.locator.grids[c], origins[row, 2 * c:2 * c + 2],
                                                    self.locator.size)
                        views[f"fovea/{cam}"].append(self.renderer.render_window(data, cam, k))
                row += 1
        return {name: np.array(v) for name, v in views.items()}

    def _render_warp(self, draws: list[Draw], q_true: np.ndarray, sizes: np.ndarray,
                     origins: np.ndarray | None) -> dict[str, np.ndarray]:
        """Clean views {'images/<camera>': (N, H, W, 3)} from batched Warp renders of all samples (calls of
        `data.render_batch` worlds, each sample with its group's fields), and with fovea window `origins` (N, 4)
        the windows {'fovea/<camera>': (N, S, S, 3)}."""
        fields = randomize.batch_fields(self.renderer.model, [d.params for d in draws])
        owner = np.repeat(np.arange(len(draws)), sizes)
        if origins is not None and self.windows is None:
            self.windows = fovea.WarpWindows(self.renderer.model, self.plan.scene, self.renderer.batch_size)
        views: dict[str, list] = {}
        for rows, n in rules.chunks(len(q_true), self.renderer.batch_size):
            chunk_fields = {k: v[owner[rows]] for k, v in fields.items()}
            rendered = {f"images/{c}": v for c, v in self.renderer.render(q_true[rows], chunk_fields).items()}
            if origins is not None:
                windows = self.windows.pixels(q_true[rows], chunk_fields, origins[rows])
                rendered.update({f"fovea/{c}": np.asarray(v) for c, v in windows.items()})
            for name, images in rendered.items():
                views.setdefault(name, []).append(images[:n])
        return {name: np.concatenate(v) for name, v in views.items()}

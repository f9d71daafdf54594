"""Two renderers with one camera geometry; both return preprocessed uint8 (H, W, 3) views.

The model's cameras carry the intrinsics of the preprocessed (cropped) view (`world._add_cameras`),
so rendering a camera directly gives the paper's network input geometry without the raw frame.

- `ClassicRenderer`: MuJoCo's OpenGL renderer (EGL headless on CPU), shadows and reflections off,
  no multisampling (fast, see FACTS.md); geoms whose bounding sphere lies outside a camera's view frustum
  are left out of that camera's scene (`in_frustum`): no pixel changes, and Mesa's software GL has fewer
  vertices to transform (the data generator at 160x120 on 2 CPU cores: 127 -> 141 samples/s end to end).
- `WarpRenderer`: MJX Warp batch ray tracing of many worlds at once (CPU or GPU).

Camera noise and exposure (`sensor_effects`, `exposed`) are applied by the caller with its own random
numbers, so the same clean render can be reused.
"""

from __future__ import annotations

import functools
import statistics

import mujoco
import numpy as np

from research.arrays import namespace
from research.sim import cameras, world


NOISE_LEVELS = 1 << 16  # the camera noise of a pixel is one of this many equally likely normal quantiles


def sensor_effects(image: np.ndarray, rng: np.random.Generator, noise_std: float, gain: float) -> np.ndarray:
    """`exposed(image, gain, noise)` with the noise drawn from `rng`: `noise_std` (0-255 units) times one of
    `NOISE_LEVELS` equally likely quantiles of the standard normal distribution per pixel value (the normal
    distribution up to its tails beyond 4.3 sigma, at a third of the cost of a normal sampler). Any shape."""
    if noise_std <= 0:
        return exposed(image, gain, np.float32(0))
    return exposed(image, gain, noise_table(float(noise_std))[rng.integers(0, NOISE_LEVELS, size=image.shape,
                                                                           dtype=np.uint16)])


def exposed(image, gain, noise):
    """uint8 `image` as the camera delivers it: times the exposure `gain` (brightness factor), plus `noise`
    (0-255 units, broadcast to the image), rounded and clipped to 0-255, in float32. numpy or jax arrays."""
    xp = namespace(image, noise)
    return xp.clip(xp.rint(image.astype(xp.float32) * gain + noise), 0, 255).astype(xp.uint8)


@functools.cache
def gaussian_quantiles() -> np.ndarray:
    """float32 (NOISE_LEVELS,): quantiles of the standard normal distribution at (k + 1/2) / NOISE_LEVELS."""
    normal = statistics.NormalDist()
    return np.array([normal.inv_cdf((k + 0.5) / NOISE_LEVELS) for k in range(NOISE_LEVELS)], np.float32)


@functools.cache
def noise_table(noise_std: float) -> np.ndarray:
    """float32 (NOISE_LEVELS,): the noise values a pixel can get, `gaussian_quantiles()` times `noise_std`
    (0-255 units); index it with uniform draws of 0..NOISE_LEVELS-1."""
    return gaussian_quantiles() * np.float32(noise_std)


def in_frustum(model: mujoco.MjModel, data: mujoco.MjData, camera: int, margin: float = 0.05) -> np.ndarray:
    """bool (ngeom,): True for geoms whose bounding sphere (`geom_rbound` about `geom_xpos`, at `data`'s
    kinematics) may reach into the view frustum of camera id `camera`, and for geoms without a finite
    bound (planes). Conservative: the frustum's half-angle tangents are widened by `margin` (relative), and
    only the four side planes and the camera's own plane are tested (no near or far clipping)."""
    width, height = (float(v) for v in model.cam_resolution[camera])
    if np.all(model.cam_sensorsize[camera] > 0):  # intrinsics in pixels (cameras.set_intrinsics)
        fx, fy, px, py = model.cam_intrinsic[camera]
        sensor_w, sensor_h = model.cam_sensorsize[camera]
        tan_x, tan_y = (sensor_w / 2 + abs(px)) / fx, (sensor_h / 2 + abs(py)) / fy
    else:
        tan_y = np.tan(np.radians(model.cam_fovy[camera]) / 2)
        tan_x = tan_y * width / height
    tan_x, tan_y = tan_x * (1 + margin), tan_y * (1 + margin)
    rot = data.cam_xmat[camera].reshape(3, 3)  # camera axes as columns; it looks along -z
    local = (data.geom_xpos - data.cam_xpos[camera]) @ rot
    x, y, depth, radius = local[:, 0], local[:, 1], -local[:, 2], model.geom_rbound
    outside = ((np.abs(x) - tan_x * depth) / np.hypot(1, tan_x) > radius) \
        | ((np.abs(y) - tan_y * depth) / np.hypot(1, tan_y) > radius) | (depth < -radius)
    return ~outside | (radius <= 0)


def view_size(model: mujoco.MjModel) -> tuple[int, int]:
    """(width, height) of the views in pixels (all cameras share the preprocessed size)."""
    sizes = {tuple(int(v) for v in model.cam_resolution[i]) for i in range(model.ncam)}
    if len(sizes) != 1:
        raise ValueError(f"cameras of the model have different resolutions {sorted(sizes)}")
    return sizes.pop()


class ClassicRenderer:
    """MuJoCo OpenGL renderer of one model's cameras; use as a context manager or call `close()`.

    Each view draws only the geoms `in_frustum` of its camera: the others are moved, for the time of the
    scene update, to geom group `HIDDEN_GROUP`, which the scene option leaves out."""

    HIDDEN_GROUP = mujoco.mjNGROUP - 1

    def __init__(self, model: mujoco.MjModel):
        self.model = model
        width, height = view_size(model)
        self._renderer = _plain_renderer(model, height, width)
        self._windows: dict[tuple[int, int], mujoco.Renderer] = {}  # (height, width) -> renderer of fovea windows
        self._option = mujoco.MjvOption()
        self._option.geomgroup[self.HIDDEN_GROUP] = 0

    def render(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """uint8 (H, W, 3) view of `camera` at `data`'s joint angles (kinematics recomputed here)."""
        self._update_scene(data, camera)
        return self._renderer.render().copy()

    def render_window(self, data: mujoco.MjData, camera: str, k: "cameras.Intrinsics") -> np.ndarray:
        """uint8 (k.height, k.width, 3): `camera` at `data`'s joint angles rendered with intrinsics `k` instead of
        its own (a fovea window, `research.sim.fovea.window_intrinsics`); the model's camera is restored after."""
        cam = self.model.camera(camera).id
        fields = ("cam_intrinsic", "cam_sensorsize", "cam_resolution", "cam_fovy")
        saved = [getattr(self.model, name)[cam].copy() for name in fields]
        if (k.height, k.width) not in self._windows:
            self._windows[(k.height, k.width)] = _plain_renderer(self.model, k.height, k.width)
        renderer, swap = self._windows[(k.height, k.width)], self._renderer
        cameras.set_intrinsics(self.model, camera, k)
        try:
            self._renderer = renderer
            return self.render(data, camera)
        finally:
            self._renderer = swap
            for name, value in zip(fields, saved):
                getattr(self.model, name)[cam] = value

    def segment(self, data: mujoco.MjData, camera: str) -> np.ndarray:
        """int (H, W) geom id seen at each pixel (-1: background)."""
        self._renderer.enable_segmentation_rendering()
        try:
            self._update_scene(data, camera)
            seg = self._renderer.render()
        finally:
            self._renderer.disable_segmentation_rendering()
        return np.where(seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM, seg[..., 0], -1)

    def _update_scene(self, data: mujoco.MjData, camera: str) -> None:
        """Kinematics and camera poses at `data`'s joints, then the scene of `camera`'s visible geoms."""
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_camlight(self.model, data)
        groups = self.model.geom_group.copy()
        self.model.geom_group[~in_frustum(self.model, data, self.model.camera(camera).id)] = self.HIDDEN_GROUP
        try:
            self._renderer.update_scene(data, camera, self._option)
        finally:
            self.model.geom_group[:] = groups

    def views(self, data: mujoco.MjData) -> dict[str, np.ndarray]:
        """Views of both cameras, {'head': ..., 'torso': ...}."""
        return {camera: self.render(data, camera) for camera in world.CAMERAS}

    def close(self) -> None:
        for renderer in (self._renderer, *self._windows.values()):
            renderer.close()
        self._windows = {}

    def __enter__(self) -> "ClassicRenderer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _plain_renderer(model: mujoco.MjModel, height: int, width: int) -> mujoco.Renderer:
    """An OpenGL renderer of height x width pixels with shadows and reflections off."""
    renderer = mujoco.Renderer(model, height, width)
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = 0
    renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = 0
    return renderer


class WarpRenderer:
    """MJX Warp batch renderer of `batch_size` worlds of one model (optionally each with its own
    randomised model fields, `randomize.batch_fields`). Runs on the default Warp device (CPU or GPU).

    MJX kinematics leaves world-fixed geoms, cameras and lights where `make_data` put them (the nominal
    model's poses), so all their world poses are recomputed here from the body poses (FACTS.md)."""

    def __init__(self, model: mujoco.MjModel, batch_size: int, segmentation: bool = False,
                 context_options: dict | None = None):
        """`context_options`: further arguments of MuJoCo Warp's `create_render_context` (e.g.
        enable_emission=False), for profiling (experiments/benchmarks/profile_device_samples.py)."""
        from mujoco import mjx
        from mujoco.mjx.warp import types as mjxw_types

        if np.any(model.light_bodyid != 0):
            raise ValueError("WarpRenderer expects all lights on the world body")
        self.model, self.batch_size = model, batch_size
        self.width, self.height = view_size(model)
        # No CUDA graph capture: Warp's capture is global to the process, and the trainer's thread (generation
        # ahead) launches and copies on the card meanwhile, which fails the capture and the copy both.
        self._mx = mjx.put_model(model, impl="warp", graph_mode=mjxw_types.GraphMode.NONE)
        options = dict(use_textures=True, use_shadows=False, render_rgb=True, render_depth=False,
                       render_seg=segmentation) | (context_options or {})
        self._context = mjx.create_render_context(model, nworld=batch_size, cam_res=(self.width, self.height),
                                                  **options)
        self._segmentation = segmentation
        self._compiled: dict[tuple[str, ...], object] = {}

    def close(self) -> None:
        """Nothing to release (the render context lives as long as this object); for the renderer interface."""

    def render(self, qpos: np.ndarray, fields: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """Views {camera: uint8 (B, H, W, 3)} of the worlds at joint angles `qpos` (B, nq), rad."""
        return {camera: np.asarray(view) for camera, view in self.pixels(qpos, fields).items()}

    def pixels(self, qpos, fields: dict | None = None) -> dict:
        """As `render`, but the views stay on the device: {camera: jax uint8 (B, H, W, 3)} (numpy or jax inputs)."""
        import jax.numpy as jnp
        from mujoco import mjx

        rgb, _ = self._run(qpos, fields)
        context = self._context.pytree()
        return {camera: jnp.round(mjx.get_rgb(context, self.model.camera(camera).id, rgb) * 255).astype(jnp.uint8)
                for camera in world.CAMERAS}

    def segment(self, qpos: np.ndarray, fields: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
        """Geom id seen at each pixel {camera: int (B, H, W)} (-1: background); needs segmentation=True."""
        from mujoco import mjx

        if not self._segmentation:
            raise ValueError("this WarpRenderer was made with segmentation=False")
        _, seg = self._run(qpos, fields)
        context = self._context.pytree()
        return {camera: np.asarray(mjx.get_segmentation(context, self.model.camera(camera).id, seg))
                for camera in world.CAMERAS}

    def _run(self, qpos, fields: dict | None):
        """Packed (rgb, segmentation) buffers of the batch (segmentation None unless enabled)."""
        import jax.numpy as jnp

        if qpos.shape != (self.batch_size, self.model.nq):
            raise ValueError(f"qpos must have shape {(self.batch_size, self.model.nq)}, got {qpos.shape}")
        fields = fields or {}
        key = tuple(sorted(fields))
        if key not in self._compiled:
            self._compiled[key] = self._build(mjx_batch(self._mx, fields)[1] if fields else None)
        mx = mjx_batch(self._mx, fields)[0] if fields else self._mx
        return self._compiled[key](mx, jnp.asarray(qpos, jnp.float32))

    def _build(self, model_axes):
        import jax
        from mujoco import mjx

        context, model, segmentation = self._context.pytree(), self.model, self._segmentation

        def one(mx, qpos):
            d = mjx.kinematics(mx, mjx.make_data(model, impl="warp").replace(qpos=qpos))
            d = mjx.refit_bvh(mx, _world_frames(mx, d), context)
            if segmentation:
                rgb, _, seg, _ = mjx.render_with_segmentation(mx, d, context)
                return rgb, seg
            return mjx.render(mx, d, context)[0], None

        return jax.jit(jax.vmap(one, in_axes=(model_axes, 0)))


def _world_frames(mx, d):
    """Data with geom, camera and light world poses computed from the body poses (fixed cameras/lights)."""
    import jax
    import jax.numpy as jnp
    from mujoco.mjx._src import math as mjx_math

    def place(body, pos, quat):
        rot = d.xmat[body]
        return (d.xpos[body] + jnp.einsum("nij,nj->ni", rot, pos),
                jnp.einsum("nij,njk->nik", rot, jax.vmap(mjx_math.quat_to_mat)(quat)))

    geom_xpos, geom_xmat = place(mx.geom_bodyid, mx.geom_pos, mx.geom_quat)
    cam_xpos, cam_xmat = place(mx.cam_bodyid, mx.cam_pos, mx.cam_quat)
    light_xdir = mx.light_dir / jnp.linalg.norm(mx.light_dir, axis=-1, keepdims=True)
    d = d.replace(geom_xpos=geom_xpos, geom_xmat=geom_xmat, cam_xpos=cam_xpos, cam_xmat=cam_xmat)
    return d.tree_replace({"_impl.light_xpos": mx.light_pos, "_impl.light_xdir": light_xdir})


def mjx_batch(mx, fields: dict[str, np.ndarray]):
    """(batched MJX model, in_axes) from an MJX model `mx` and per-world model fields {name: (B, ...)}
    (`randomize.batch_fields`), for `jax.vmap(f, in_axes=(in_axes, ...))(batched, ...)` over the worlds."""
    import jax
    import jax.numpy as jnp

    in_axes = jax.tree_util.tree_map(lambda _: None, mx)
    in_axes = in_axes.tree_replace({name: 0 for name in fields})
    batched = mx.tree_replace({name: jnp.asarray(value) for name, value in fields.items()})
    return batched, in_axes

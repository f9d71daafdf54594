"""Measure renderer throughput (views per second, both cameras counted) at 160x120 and 640x480.

    python experiments/benchmarks/render_speed.py [--batch 16] [--repeats 3] [--tessellation] [--out FILE.md]

Classic: one model, frames rendered one after another. Warp: a batch of randomised worlds per call
(compile and first call excluded). With --tessellation, also the classic renderer at 160x120 with coarser
meshes for MuJoCo's primitives (`vis.quality` numslices, numstacks, numquads; the world uses MuJoCo's
defaults 28, 16, 4): ms per view and the share of pixels that differ from the default's view.
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import time  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from common import machine_line, table_header, table_row  # noqa: E402
from research.cli import tee  # noqa: E402
from research.sim import randomize, render, world  # noqa: E402
from research.sim.config import SceneConfig  # noqa: E402


def classic_rate(cfg: SceneConfig, frames: int) -> float:
    """Classic views per second (both cameras of one frame count two), one frame after another."""
    model = world.build(cfg).model
    data = mujoco.MjData(model)
    data.qpos[:] = world.READY_POSE
    with render.ClassicRenderer(model) as renderer:
        renderer.views(data)
        start = time.perf_counter()
        for _ in range(frames):
            renderer.views(data)
        return 2 * frames / (time.perf_counter() - start)


def warp_rate(cfg: SceneConfig, batch: int, repeats: int) -> float:
    """Warp views per second over `repeats` calls of a batch of `batch` randomised worlds (after a first call)."""
    model = world.build(cfg).model
    rng = np.random.default_rng(0)
    fields = randomize.batch_fields(model, [randomize.sample_group(cfg, rng, 6) for _ in range(batch)])
    qpos = np.tile(world.READY_POSE, (batch, 1))
    renderer = render.WarpRenderer(model, batch)
    renderer.render(qpos, fields)
    start = time.perf_counter()
    for _ in range(repeats):
        renderer.render(qpos, fields)
    return 2 * batch * repeats / (time.perf_counter() - start)


def tessellation_table(frames: int) -> None:
    """Classic ms per view at 160x120 and pixels changed, for coarser primitive meshes."""
    model = world.build(SceneConfig(image_scale=0.25)).model
    data = mujoco.MjData(model)
    data.qpos[:] = world.READY_POSE
    print("\n" + table_header("numslices, numstacks, numquads", "ms per view", "pixels changed",
                              "mean change (grey levels)"))
    reference = None
    for slices, stacks, quads in ((28, 16, 4), (16, 8, 4), (12, 6, 2)):
        model.vis.quality.numslices, model.vis.quality.numstacks, model.vis.quality.numquads = slices, stacks, quads
        with render.ClassicRenderer(model) as renderer:  # the meshes are made with the GL context
            views = renderer.views(data)
            start = time.perf_counter()
            for _ in range(frames):
                renderer.views(data)
            ms = (time.perf_counter() - start) / (2 * frames) * 1e3
        image = np.concatenate([views[c] for c in world.CAMERAS]).astype(int)
        reference = image if reference is None else reference
        print(table_row(f"{slices}, {stacks}, {quads}", f"{ms:.2f}", f"{np.mean(image != reference):.2%}",
                        f"{np.abs(image - reference).mean():.3f}"), flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--tessellation", action="store_true", help="also time coarser primitive meshes (classic)")
    p.add_argument("--out", default=None, help="also write the report to this file (e.g. results/bench/...md)")
    args = p.parse_args()
    with tee(args.out):
        _run(args)


def _run(args: argparse.Namespace) -> None:
    print(machine_line() + "\n")
    for scale in (0.25, 1.0):
        cfg = SceneConfig(image_scale=scale)
        size = f"{round(640 * scale)}x{round(480 * scale)}"
        print(f"{size}: classic {classic_rate(cfg, 100):.0f} views/s, "
              f"warp {warp_rate(cfg, args.batch, args.repeats):.1f} views/s (batch {args.batch})", flush=True)
    if args.tessellation:
        tessellation_table(100)


if __name__ == "__main__":
    main()

"""How many millimetres one pixel spans at the screw's slot, per camera and network input resolution.

    python experiments/pixel_footprint.py [CONFIG] [key=value ...] [--groups 60] [--scales 0.25 0.5 1.0]
                                          [--out results/pixel_footprint.md]

For each of the config's first `--groups` measurement groups (its randomised fixture, screw and head angles),
the slot's depth in each camera with the head at the group's benchmark angles (the arm does not move the
cameras), and from it the footprint of one pixel there: depth / f, for the horizontal and the vertical focal
length of the preprocessed view. A network that reads the tip's offset from the images resolves it to a
fraction of this; the paper's 0.8-1.3 mm at 640x480 is the yardstick. Prints a Markdown table (median and
range over groups) and writes it to --out. Machine: any (a few seconds; no rendering).
"""

from research.env import configure

configure()

import argparse  # noqa: E402
import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from research import cli  # noqa: E402
from research.config import load_config  # noqa: E402
from research.data.plan import Plan  # noqa: E402
from research.sim import cameras, world  # noqa: E402


def slot_depths(config_path: str, overrides: list[str], groups: int) -> dict[str, np.ndarray]:
    """Per camera, the slot's depth (m, along the viewing axis) with the head at each group's benchmark angles."""
    config = load_config(config_path, overrides)
    plan = Plan(config.scene, config.data, config.seed)
    depths: dict[str, list[float]] = {cam: [] for cam in world.CAMERAS}
    for index in range(groups):
        draw = plan.draw(index)
        model = plan.group_model(draw)
        data = mujoco.MjData(model)
        data.qpos[:] = plan.home
        data.qpos[plan.head_adr] = draw.head_q[0]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        slot = data.site(world.slot_site(draw.screw)).xpos
        for cam in world.CAMERAS:
            cam_id = model.camera(cam).id
            in_cam = data.cam_xmat[cam_id].reshape(3, 3).T @ (slot - data.cam_xpos[cam_id])
            depths[cam].append(-in_cam[2])
    return {cam: np.array(d) for cam, d in depths.items()}


def footprint_table(depths: dict[str, np.ndarray], scales: list[float]) -> str:
    """Markdown: per camera and scale, mm per pixel at the slot (median [min-max] over groups)."""
    lines = ["| camera | slot depth (mm) | resolution | mm per pixel, horizontal | mm per pixel, vertical |",
             "|---|---|---|---|---|"]
    for cam, depth in depths.items():
        for scale in scales:
            k = cameras.crop_intrinsics(cam, scale)
            cells = [f"{np.median(depth / f) * 1e3:.2f} [{depth.min() / f * 1e3:.2f}-{depth.max() / f * 1e3:.2f}]"
                     for f in (k.fx, k.fy)]
            lines.append(f"| {cam} | {np.median(depth) * 1e3:.0f} [{depth.min() * 1e3:.0f}-{depth.max() * 1e3:.0f}] "
                         f"| {k.width}x{k.height} | {cells[0]} | {cells[1]} |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("config", nargs="?", default="configs/cpu_default.yaml")
    p.add_argument("overrides", nargs="*")
    p.add_argument("--groups", type=int, default=60)
    p.add_argument("--scales", type=float, nargs="+", default=[0.25, 0.5, 1.0])
    p.add_argument("--out", default="results/pixel_footprint.md")
    cli.add_traceback_flag(p)
    args = p.parse_args()
    cli.one_line_refusals(args)
    if args.groups < 1:
        sys.exit(f"error: --groups must be at least 1, got {args.groups}")
    table = footprint_table(slot_depths(args.config, args.overrides, args.groups), args.scales)
    command = "python experiments/pixel_footprint.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    text = (f"# Pixel footprint at the screw's slot\n\nMade by `{command}`: the slot's depth in each camera at "
            f"the benchmark head angles of {args.groups} measurement groups, and one pixel's width there (depth / focal "
            "length of the preprocessed view); median [min-max] over groups.\n\n" + table + "\n")
    print(table)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(out)


if __name__ == "__main__":
    main()

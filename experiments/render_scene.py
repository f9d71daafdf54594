"""Render a contact sheet of the simulated scene: head and torso views for M4/M6/M8, tool tip on the
slot centre and offset by 5, 20 and 80 mm, randomisation on, at 640x480 and at the config's resolution.

    python experiments/render_scene.py [CONFIG.yaml] [key=value ...] [--out results/figures/scene_views.jpg]

Each row: one screw and offset. Columns: head 640x480, torso 640x480, then head and torso at
`scene.image_scale` (stacked, shown at 320x240 with nearest-neighbour pixels so they stay visible).
"""

from research.env import configure

configure()

import dataclasses  # noqa: E402
import pathlib  # noqa: E402
import time  # noqa: E402

import cv2  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from research import cli  # noqa: E402
from research.seeding import stream  # noqa: E402
from research.sim import placement, randomize, render, robot, world  # noqa: E402

OFFSETS_MM = (0, 5, 20, 80)
OFFSET_DIRECTION = np.array([0.6, -0.6, 0.5]) / np.linalg.norm([0.6, -0.6, 0.5])  # tip minus slot, world


def place(model: mujoco.MjModel, group: randomize.GroupParams, offset_m: float, scene) -> mujoco.MjData:
    """Data with the true tool tip at the slot centre + offset (tool axis on the misaligned screw axis),
    the head looking between tip and slot, plus the group's head-angle jitter."""
    data = mujoco.MjData(model)
    data.qpos[robot.robot_qpos_addresses(model)] = world.READY_POSE
    target = placement.tool_target(model, data, group.screw, offset=offset_m * OFFSET_DIRECTION,
                                   misalignment=group.misalignment)
    result = placement.solve_ik(model, data, world.TIP_SITE, *target)
    if not result.converged(1e-4, 1e-3):
        print(f"  warning: IK left {result.position_error * 1e3:.2f} mm, {result.rotation_error:.4f} rad")
    between = (data.site(world.TIP_SITE).xpos + data.site(world.slot_site(group.screw)).xpos) / 2
    placement.aim_head(model, data, between)
    head = [model.joint(j).qposadr[0] for j in world.HEAD_JOINTS]
    data.qpos[head] += group.head_angles - [scene.head_yaw, scene.head_pitch]
    return data


def views(model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator, scene, exposure: float):
    """Preprocessed camera views with camera noise and exposure, {camera: uint8 (H, W, 3)}."""
    with render.ClassicRenderer(model) as renderer:
        clean = renderer.views(data)
    return {cam: render.sensor_effects(img, rng, scene.camera_noise_std, exposure) for cam, img in clean.items()}


def label(image: np.ndarray, text: str) -> np.ndarray:
    out = image.copy()
    cv2.putText(out, text, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 3, cv2.LINE_AA)
    cv2.putText(out, text, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1, cv2.LINE_AA)
    return out


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--out", default="results/figures/scene_views.jpg")
    args, config = cli.parse(p)
    small_scene = config.scene
    full_scene = dataclasses.replace(small_scene, image_scale=1.0)
    full_model, small_model = world.build(full_scene).model, world.build(small_scene).model
    rng = stream(config.seed, "scene", 1)
    rows, seconds, frames = [], 0.0, 0
    for screw in small_scene.screws:
        group = randomize.sample_group(small_scene, rng, screw)
        full_group, small_group = randomize.apply(full_model, group), randomize.apply(small_model, group)
        for offset_mm in OFFSETS_MM:
            data = place(full_group, group, offset_mm / 1000, small_scene)
            start = time.perf_counter()
            big = views(full_group, data, rng, full_scene, group.exposure)
            small = views(small_group, data, rng, small_scene, group.exposure)
            seconds, frames = seconds + time.perf_counter() - start, frames + 4
            side = np.concatenate([cv2.resize(small[c], (320, 240), interpolation=cv2.INTER_NEAREST)
                                   for c in world.CAMERAS], axis=0)
            text = f"M{screw}  offset {offset_mm} mm"
            rows.append(np.concatenate([label(big["head"], f"{text}  head 640x480"),
                                        label(big["torso"], "torso 640x480"),
                                        label(side, f"{small['head'].shape[1]}x{small['head'].shape[0]}")],
                                       axis=1))
            print(f"{text}: rendered")
    sheet = np.concatenate(rows, axis=0)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(out), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, 92])  # a PNG is 15 MB
    print(f"wrote {out} ({sheet.shape[1]}x{sheet.shape[0]}); {frames} views in {seconds:.1f} s "
          f"(renderer set-up included)")


if __name__ == "__main__":
    main()

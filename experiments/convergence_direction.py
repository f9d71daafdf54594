"""Where the tip is when the servo stops: the residual offset along each camera's line of sight and across it.

    python experiments/convergence_direction.py [CONFIG] [key=value ...] [--out results/<name>/convergence_direction.md]

The paper's failure case for DET-SPH (Sec. IV): the tip on the line from the head camera to the screw head,
where both views show it centred over the head and the network believes it aligned. This script reads each
evaluated point's trials (eval/trials.csv, eval/trajectories.csv) and, for every trial that converged, splits
the true tip-minus-slot offset of its last estimate into the component along the camera's line of sight to
the slot and the component across it. The lines of sight are those of the nominal world (fixture in its
nominal place, head at its nominal yaw and pitch; the randomised scene moves them by a few degrees). For
offsets with no preferred direction, |along| / |offset| has median 0.5 and exceeds cos 45 deg in 29% of
trials; more than that means the servo stops short along that camera's line of sight.
"""

from research.env import configure

configure()

import pathlib  # noqa: E402
import shlex  # noqa: E402
import sys  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from research import cli  # noqa: E402
from research.evaluate import estimation_error  # noqa: E402
from research.files import csv_file, read_csv  # noqa: E402
from research.pipeline import point_dir  # noqa: E402
from research.sim import world  # noqa: E402
from research.sweep import sweep_configs  # noqa: E402

CAMERA_SITES = {"head": world.HEAD_CAM_SITE, "torso": world.TORSO_CAM_SITE}
DIRECTIONS = (*CAMERA_SITES, "vertical")  # the two lines of sight, and the screw's axis for comparison
ISOTROPIC_BEYOND_45 = 1 - np.cos(np.pi / 4)  # P(|along| / |offset| > cos 45 deg) for a uniform direction


def lines_of_sight(config) -> dict[int, dict[str, np.ndarray]]:
    """Per screw size (mm) and camera, the unit vector from the camera to the slot centre (torso frame), and
    the vertical (the screw's axis)."""
    model = world.build(config.scene).model
    data = mujoco.MjData(model)
    for joint, angle in zip(world.HEAD_JOINTS, (config.scene.head_yaw, config.scene.head_pitch)):
        data.qpos[model.joint(joint).qposadr[0]] = angle
    mujoco.mj_kinematics(model, data)
    out = {}
    for screw in config.scene.screws:
        slot = data.site(world.slot_site(screw)).xpos
        out[screw] = {cam: (slot - data.site(site).xpos) / np.linalg.norm(slot - data.site(site).xpos)
                      for cam, site in CAMERA_SITES.items()}
        out[screw]["vertical"] = np.array([0.0, 0.0, 1.0])
    return out


def final_offsets(eval_dir: pathlib.Path) -> list[tuple[int, np.ndarray]]:
    """(screw, true offset in mm at the last estimate) of every converged trial of one evaluated point."""
    rows = estimation_error.last_estimates(read_csv(eval_dir / "trajectories.csv"), read_csv(eval_dir / "trials.csv"))
    return [(int(r["screw"]), np.array([float(r[f"true_{a}_mm"]) for a in "xyz"])) for r in rows]


def direction_rows(name: str, offsets: list[tuple[int, np.ndarray]], rays: dict) -> list[str]:
    """Markdown rows of one sweep point: per direction, the along / across split of its converged trials' offsets."""
    rows = []
    norm = np.array([np.linalg.norm(t) for _, t in offsets])
    for cam in DIRECTIONS:
        along = np.array([abs(t @ rays[screw][cam]) for screw, t in offsets])
        across = np.sqrt(np.maximum(norm ** 2 - along ** 2, 0))
        share = along / np.maximum(norm, 1e-12)
        rows.append(f"| {name} | {len(offsets)} | {cam} | {np.median(norm):.2f} | {np.median(along):.2f} | "
                    f"{np.median(across):.2f} | {np.median(share):.2f} | {np.mean(share > np.cos(np.pi / 4)):.0%} |")
    return rows


def main() -> None:
    p = cli.parser(__doc__)
    p.set_defaults(config="configs/paper.yaml")
    p.add_argument("--out", default=None, help="default: results/<config name>/convergence_direction.md")
    args, base = cli.parse(p)
    rays = lines_of_sight(base)
    rows, missing = [], []
    for name, config in sweep_configs(args.config, args.overrides):
        eval_dir = point_dir(config) / "eval"
        if not csv_file(eval_dir / "trajectories.csv").is_file():
            missing.append(str(eval_dir))
            continue
        rows += direction_rows(name, final_offsets(eval_dir), rays)
    if not rows:
        sys.exit(f"error: no evaluated point of {args.config} (looked for {', '.join(missing)})")
    command = "python experiments/convergence_direction.py " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    deg = lambda a, b: np.degrees(np.arccos(abs(a @ b)))  # noqa: E731
    angles = ", ".join(f"M{s}: head {deg(rays[s]['head'], rays[s]['vertical']):.0f} deg from vertical, torso "
                       f"{deg(rays[s]['torso'], rays[s]['vertical']):.0f}, {deg(rays[s]['head'], rays[s]['torso']):.0f} "
                       "between them" for s in base.scene.screws)
    text = "\n".join([
        "# Where the tip is when the servo stops: along each camera's line of sight, and across it", "",
        f"Made by `{command}` from each point's eval/trials.csv and eval/trajectories.csv: the true tip-minus-slot "
        "offset at the last estimate of every converged trial, split along and across the line from the camera "
        "to the slot (nominal world). Medians in mm; `share` = |along| / |offset|; for offsets with no preferred "
        f"direction its median is 0.50 and it exceeds cos 45 deg in {ISOTROPIC_BEYOND_45:.0%} of trials. Lines of "
        f"sight: {angles}.", "",
        "| point | converged trials | direction | offset | along the line of sight | across it | share, median "
        "| share > cos 45 deg |",
        "|---|---|---|---|---|---|---|---|", *rows, ""])
    out = pathlib.Path(args.out or f"results/{base.name}/convergence_direction.md")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text)
    print(text)
    print(out)


if __name__ == "__main__":
    main()

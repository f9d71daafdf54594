"""Where the slot starts in each network view, beside the trials that failed: a failure whose slot started at an image
border is the scene's as much as the estimator's.

    python experiments/start_views.py configs/paper.yaml [key=value ...] [--out results/<name>/start_views.md]

Each trial of results/<name>/trials.csv is placed again exactly as the evaluation placed it (same seed stream, same
IK: `research.evaluate.plant.place_start`), and the slot centre is projected into the head and the torso camera's
network view (the crop at `scene.image_scale` the networks see). Border distance: the smallest of u, 1 - u, v, 1 - v
(u, v: the pixel over the view's width and height); the evaluation draws only starts with tip and slot at least
`research.sim.placement.VIEW_MARGIN` inside. Writes the Markdown table (per screw: the border distance's quantiles
over the starts; per failed trial: the models that failed it, how, and its border distance with its rank among the
screw's starts). CPU: ~0.2 s a start.
"""

from research.env import configure

configure()

import pathlib  # noqa: E402
import sys  # noqa: E402

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from research import cli, files  # noqa: E402
from research.config import Config  # noqa: E402
from research.evaluate import stats  # noqa: E402
from research.evaluate.plant import place_start, trial_world  # noqa: E402
from research.evaluate.trial import TrialSpec, rejudge  # noqa: E402
from research.reproduce import results_dir  # noqa: E402
from research.sim import cameras, world  # noqa: E402


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--out", default=None, help="Markdown file (default: results/<name>/start_views.md)")
    args, config = cli.parse(p)
    trials = results_dir(config) / "trials.csv"
    if not trials.is_file():
        sys.exit(f"error: {trials} not found: run `python experiments/reproduce.py {args.config}` first")
    rows = rejudge(stats.read_rows([trials]), config.eval)
    starts = sorted({(int(r["screw"]), int(r["seed"])) for r in rows})
    scene = trial_world(config)
    views = {start: slot_in_views(scene, config, TrialSpec(*start)) for start in starts}
    command = "python experiments/start_views.py " + " ".join([str(args.config), *args.overrides])
    out = pathlib.Path(args.out) if args.out else results_dir(config) / "start_views.md"
    files.write_text(out, markdown(rows, views, command))
    print(out.read_text())


def slot_in_views(scene: world.World, config: Config, spec: TrialSpec) -> dict[str, tuple[float, float]]:
    """Per camera, the slot centre's (u, v) at the trial's start in `scene` (the trials' world) as fractions of
    its network view's width and height."""
    model, data, _, _ = place_start(scene, config, spec)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_camlight(model, data)
    slot = data.site(world.slot_site(spec.screw)).xpos
    out = {}
    for cam in world.CAMERAS:
        i = model.camera(cam).id
        k = cameras.crop_intrinsics(cam, config.scene.image_scale)
        u, v = cameras.project(k, data.cam_xpos[i], data.cam_xmat[i].reshape(3, 3), slot)
        out[cam] = (float(u) / k.width, float(v) / k.height)
    return out


def border_distance(uv: tuple[float, float]) -> float:
    """The smallest distance of (u, v) (fractions of the view) to any border of the view."""
    return min(uv[0], 1 - uv[0], uv[1], 1 - uv[1])


def markdown(rows: list[dict], views: dict[tuple[int, int], dict[str, tuple[float, float]]], command: str) -> str:
    cams = list(world.CAMERAS)
    by_screw = {(screw, c): sorted(border_distance(v[c]) for (s, _), v in views.items() if s == screw)
                for screw in {s for s, _ in views} for c in cams}  # each screw's starts, nearest the border first
    lines = ["# Where the slot started in each network view, and the trials that failed", "",
             f"Made by `{command}` from trials.csv beside it. Border distance: the slot centre's smallest distance to "
             "an image border at the trial's start, as a fraction of the view's width or height.", "",
             "| screw | starts | " + " | ".join(f"{c}: border distance 5% / 50% / 95%" for c in cams) + " |",
             "|---|---|" + "---|" * len(cams)]
    for screw in sorted({s for s, _ in views}):
        cells = [" / ".join(f"{q:.3f}" for q in np.percentile(by_screw[(screw, c)], [5, 50, 95])) for c in cams]
        lines.append(f"| M{screw} | {len(by_screw[(screw, cams[0])])} | " + " | ".join(cells) + " |")
    lines += ["", "Failed trials (a row per start that any model failed):", "",
              "| screw | seed | failed by (reason) | " + " | ".join(f"{c}: u, v / border distance (rank)" for c in cams)
              + " |", "|---|---|---|" + "---|" * len(cams)]
    failed = sorted({(int(r["screw"]), int(r["seed"])) for r in rows if not r["success"]})
    for screw, seed in failed:
        who = ", ".join(f"{r['model']} ({r['reason']})" for r in rows
                        if (int(r["screw"]), int(r["seed"])) == (screw, seed) and not r["success"])
        cells = []
        for c in cams:
            u, v = views[(screw, seed)][c]
            d, same = border_distance((u, v)), by_screw[(screw, c)]
            cells.append(f"{u:.2f}, {v:.2f} / {d:.3f} ({same.index(d) + 1} of {len(same)})")
        lines.append(f"| M{screw} | {seed} | {who} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()

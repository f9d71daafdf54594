"""Benchmark the controller's SLSQP IK on the simulated humanoid's right arm.

    python experiments/bench_ik.py [CONFIG.yaml] [key=value ...] [--solves N]

Start poses: the tool placed above the screws as in evaluation trials; targets: the end effector moved
by a 50 Hz servo step (1 mm), a 10 Hz-sized jump (1 cm) and a large one (5 cm), orientation held.
Prints a table of solve time (median, p95, ms), position residual (median, max, m) and the share of
solves within tolerance. Times are on this CPU, one core, shared with whatever else runs.
"""

from research.env import configure

configure()

import time  # noqa: E402

import numpy as np  # noqa: E402

from research import cli  # noqa: E402
from research.control.ik import IKSolver  # noqa: E402
from research.control.kinematics import Kinematics  # noqa: E402
from research.evaluate.plant import setup_trial  # noqa: E402
from research.evaluate.trial import trial_specs  # noqa: E402
from research.sim import world  # noqa: E402

STEPS_M = {"50 Hz step (1 mm)": 0.001, "jump (1 cm)": 0.01, "jump (5 cm)": 0.05}


def main() -> None:
    p = cli.parser(__doc__)
    p.add_argument("--solves", type=int, default=500, help="solves per row")
    args, config = cli.parse(p)
    scene = world.build(config.scene)
    kin = Kinematics(scene.kinematics_xml, world.ARM_JOINTS, world.EE_SITE)
    c = config.control
    ik = IKSolver(kin, tolerance=c.ik_tolerance, restarts=c.ik_restarts, rotation_weight=c.ik_rotation_weight,
                  restart_spread=c.ik_restart_spread)
    specs = trial_specs(config.eval, list(config.scene.screws))[:20]
    starts = [setup_trial(scene, config, spec, kin).servo.q_command for spec in specs]
    rng = np.random.default_rng(0)
    print(f"{'targets':<20} {'n':>5} {'median ms':>10} {'p95 ms':>8} {'median res m':>13} {'max res m':>10} "
          f"{'ok %':>6} {'mean tries':>10}")
    for name, size in STEPS_M.items():
        times, residuals, tries = [], [], []
        for k in range(args.solves):
            q0 = starts[k % len(starts)]
            p0, r0 = kin.pose(q0)
            direction = rng.normal(size=3)
            target = p0 + size * direction / np.linalg.norm(direction)
            t = time.perf_counter()
            result = ik.solve(target, r0, q0)
            times.append(time.perf_counter() - t)
            residuals.append(result.position_error)
            tries.append(result.attempts)
        ms = np.array(times) * 1e3
        res = np.array(residuals)
        print(f"{name:<20} {len(ms):>5} {np.median(ms):>10.3f} {np.percentile(ms, 95):>8.3f} {np.median(res):>13.2e} "
              f"{res.max():>10.2e} {100 * np.mean(res <= c.ik_tolerance):>6.1f} {np.mean(tries):>10.2f}")


if __name__ == "__main__":
    main()

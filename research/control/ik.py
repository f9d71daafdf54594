"""Inverse kinematics by NLopt SLSQP (paper Sec. II-E, eq. nlp for ik).

    min_q  |p(q) - y|^2 + w^2 |log(R_y^T R(q))|^2      s.t.  lb <= q <= ub

p, R: the end-effector frame's position (m) and rotation from pinocchio (torso frame); y, R_y: the
target position and the orientation to hold (the trial's start orientation); w (m/rad) weighs one
radian of rotation error like w metres of position error. The gradient is exact:
2 J_p^T e_p + 2 w^2 (Jlog3(e_R) R^T J_w)^T e_R.

SLSQP is seeded with the current joints, so consecutive 50 Hz solves stay on one branch of the
redundant arm. NLopt's return code says little (it nearly always reports FTOL_REACHED), so success
is judged by the position residual; above tolerance, a few restarts from seeds perturbed by
`restart_spread` rad are tried and the best solution kept.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import nlopt
import numpy as np
import pinocchio as pin

from research.control.kinematics import Kinematics


@dataclass(frozen=True)
class IKResult:
    """q (rad); position residual |p(q) - y| (m); rotation residual |log(R_y^T R(q))| (rad); success:
    position residual within tolerance; attempts: SLSQP solves run (1 + restarts used)."""

    q: np.ndarray
    position_error: float
    rotation_error: float
    success: bool
    attempts: int


class IKSolver:
    """SLSQP position + orientation IK over the joints of a `Kinematics`."""

    def __init__(self, kin: Kinematics, tolerance: float = 1e-6, restarts: int = 3,
                 rotation_weight: float = 0.1, restart_spread: float = 0.1, max_evals: int = 200,
                 seed: int = 0) -> None:
        self.kin = kin
        self.tolerance = tolerance
        self.restarts = restarts
        self.rotation_weight = rotation_weight
        self.restart_spread = restart_spread
        self.rng = np.random.default_rng(seed)
        self.opt = nlopt.opt(nlopt.LD_SLSQP, kin.nq)
        self.opt.set_lower_bounds(kin.lower)
        self.opt.set_upper_bounds(kin.upper)
        self.opt.set_stopval((0.1 * tolerance) ** 2)  # well inside tolerance: stop early
        self.opt.set_ftol_abs(1e-20)
        self.opt.set_xtol_abs(1e-12)
        self.opt.set_maxeval(max_evals)
        self._target = np.zeros(3)
        self._rotation = np.eye(3)
        self._best_f, self._best_q = np.inf, np.zeros(kin.nq)  # the best point of the running solve
        self.opt.set_min_objective(self._objective)

    def solve(self, target: np.ndarray, rotation: np.ndarray, seed_q: np.ndarray) -> IKResult:
        """Joints putting the frame at `target` (3,) m with orientation `rotation` (3, 3), from `seed_q`."""
        self._target = np.asarray(target, dtype=float)
        self._rotation = np.asarray(rotation, dtype=float)
        start = np.clip(np.asarray(seed_q, dtype=float), self.kin.lower, self.kin.upper)
        best = self._run(start)
        attempts = 1
        while not best.success and attempts <= self.restarts:
            start = np.clip(best.q + self.rng.normal(0.0, self.restart_spread, self.kin.nq),
                            self.kin.lower, self.kin.upper)
            result = self._run(start)
            attempts += 1
            if result.position_error < best.position_error:
                best = result
        return dataclasses.replace(best, attempts=attempts)

    def _run(self, start: np.ndarray) -> IKResult:
        """One SLSQP solve from `start`; the best point it evaluated."""
        self._best_f, self._best_q = np.inf, start
        try:
            self.opt.optimize(start)
        except nlopt.RoundoffLimited:  # converged as far as floating point allows: keep the best point
            pass
        q = np.clip(self._best_q, self.kin.lower, self.kin.upper)
        p, rot = self.kin.pose(q)
        position_error = float(np.linalg.norm(p - self._target))
        rotation_error = float(np.linalg.norm(pin.log3(self._rotation.T @ rot)))
        return IKResult(q, position_error, rotation_error, position_error <= self.tolerance, attempts=1)

    def _objective(self, q: np.ndarray, grad: np.ndarray) -> float:
        p, rot, jac = self.kin.pose_and_jacobian(q)
        e_p = p - self._target
        rot_error = self._rotation.T @ rot
        e_r = pin.log3(rot_error)
        w2 = self.rotation_weight ** 2
        if grad.size > 0:
            j_rot = pin.Jlog3(rot_error) @ rot.T @ jac[3:]
            grad[:] = 2.0 * (jac[:3].T @ e_p) + 2.0 * w2 * (j_rot.T @ e_r)
        value = float(e_p @ e_p + w2 * (e_r @ e_r))
        if value < self._best_f:
            self._best_f, self._best_q = value, q.copy()
        return value

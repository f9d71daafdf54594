"""The dual-rate servo of one arm (paper Sec. II-A, II-E): 10 Hz targets, 50 Hz IK joint commands.

10 Hz (`on_estimate`): the estimator's offset d (tool minus target, torso frame, m) gives the
end-effector target  x* = x_ref - d, where x_ref is the end effector when the images were taken.
By default x_ref is the *commanded* end effector (the intermediate target) rather than the
encoder FK: then the loop settles exactly where the estimate is zero, whatever the tracking error
of the finite-stiffness joints (with encoder FK it would settle with d equal to that lag).
An estimate that is NaN or longer than `max_estimate` (outside the trained range) stops the motion, and so
do `EDGE_ESTIMATES` estimates in a row that ask to leave the workspace box through a side or the top while
the command is already there (reason 'pinned_at_workspace_edge': a constant wrong estimate does this, since
each target is taken from where the last one led).

50 Hz (`step`): v = gain (x* - y), clipped to `max_speed`; the intermediate target y += v dt is kept
inside the workspace box; IK (orientation held at the start) gives q, whose change per tick is
clipped to `max_joint_speed` dt and to the joint limits; q is the joint command.

Stopping rule (`converged`): converged once |d| is below `converge_threshold` for `converge_ticks` consecutive
estimates (`converge_on` 'every') or once the per-axis median of the last `converge_ticks` estimates is
('median': one wild estimate among them, such as a jump of the tool, moves it little); a threshold of 0 never
converges. Still running at `time_limit`: stopped with reason 'timeout'. (An evaluation judges only a converged
trial a success, so these settings, `config.STOPPING_RULE`, are the protocol's, the same for every model of a
table.)
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from research.control import safety
from research.control.config import CONVERGE_ON, ControlConfig
from research.control.ik import IKSolver

RUNNING, CONVERGED, STOPPED = "running", "converged", "stopped"
TIMEOUT = "timeout"  # the reason of a stop at control.time_limit
PINNED = "pinned_at_workspace_edge"  # the stop's reason when the estimates hold the tool at the box's edge
EDGE_ESTIMATES = 10  # estimates in a row (1 s at 10 Hz) asking beyond the box while the command is on its edge
EDGE_TOLERANCE = 0.001  # how close to the box's face the command counts as on it, m


def converged(recent: Sequence[np.ndarray], threshold: float, ticks: int, on: str) -> bool:
    """The stopping rule on the last estimates (offsets (3,), m, oldest first): `ticks` of them, and each
    (`on` 'every') or their per-axis median (`on` 'median') shorter than `threshold` m."""
    if len(recent) < ticks:
        return False
    last = np.asarray(list(recent)[-ticks:], dtype=float)
    if on == "every":
        return bool(np.all(np.linalg.norm(last, axis=1) < threshold))
    if on == "median":
        return bool(np.linalg.norm(np.median(last, axis=0)) < threshold)
    raise ValueError(f"unknown stopping rule {on!r}: one of {CONVERGE_ON}")


@dataclass
class ServoLog:
    """What happened: status, why it stopped (empty while fine), ticks and IK failures."""

    status: str = RUNNING
    reason: str = ""
    estimates: int = 0
    steps: int = 0
    ik_failures: int = 0
    worst_ik_error: float = 0.0  # m


class Servo:
    """One arm's servo state. Positions are of the end-effector frame (torso frame, m), joints in rad."""

    def __init__(self, cfg: ControlConfig, ik: IKSolver, q_start: np.ndarray, workspace_center: np.ndarray) -> None:
        self.cfg = cfg
        self.ik = ik
        self.q_command = np.asarray(q_start, dtype=float).copy()
        self.command, self.rotation = ik.kin.pose(self.q_command)  # intermediate target y, held orientation
        self.target = self.command.copy()
        self.box_center = np.asarray(workspace_center, dtype=float)
        self.recent: deque[np.ndarray] = deque(maxlen=cfg.converge_ticks)  # the last estimates, m
        self.pinned = 0  # estimates in a row asking beyond the box's side or top with the command on that face
        self.log = ServoLog()

    @property
    def active(self) -> bool:
        return self.log.status == RUNNING

    def reference(self, q_encoders: np.ndarray) -> np.ndarray:
        """The end effector (m) an estimate is subtracted from: the command, or encoder FK."""
        if self.cfg.reference == "encoders":
            return self.ik.kin.pose(q_encoders)[0]
        return self.command.copy()

    def on_estimate(self, offset: np.ndarray, reference: np.ndarray) -> None:
        """10 Hz: a new estimate `offset` (3,) m of images taken when the end effector was at `reference`."""
        if not self.active:
            return
        self.log.estimates += 1
        problem = safety.estimate_problem(offset, self.cfg.max_estimate)
        if problem:
            self._stop(problem)
            return
        wanted = reference - offset
        self.target = safety.clamp_to_box(wanted, self.box_center, self.cfg.workspace_half_size,
                                          self.cfg.workspace_floor)
        pinned = safety.pinned_at_box(wanted, self.command, self.box_center, self.cfg.workspace_half_size,
                                      EDGE_TOLERANCE)
        self.pinned = self.pinned + 1 if pinned else 0
        if self.pinned >= EDGE_ESTIMATES:
            self._stop(PINNED)
            return
        self.recent.append(np.asarray(offset, dtype=float))
        if converged(self.recent, self.cfg.converge_threshold, self.cfg.converge_ticks, self.cfg.converge_on):
            self.log.status = CONVERGED

    def step(self) -> np.ndarray:
        """50 Hz: advance the intermediate target and return the joint command (rad). Holds once not running."""
        if not self.active:
            return self.q_command
        dt = 1.0 / self.cfg.control_hz
        velocity = safety.limit_norm(self.cfg.gain * (self.target - self.command), self.cfg.max_speed)
        self.command = safety.clamp_to_box(self.command + velocity * dt, self.box_center,
                                           self.cfg.workspace_half_size, self.cfg.workspace_floor)
        result = self.ik.solve(self.command, self.rotation, self.q_command)
        if not result.success:
            self.log.ik_failures += 1
        self.log.worst_ik_error = max(self.log.worst_ik_error, result.position_error)
        self.q_command = safety.limit_joint_step(result.q, self.q_command, self.cfg.max_joint_speed * dt,
                                                 self.ik.kin.lower, self.ik.kin.upper)
        self.log.steps += 1
        return self.q_command

    def time_out(self) -> None:
        """The time limit passed while still running."""
        if self.active:
            self._stop(TIMEOUT)

    def _stop(self, reason: str) -> None:
        self.target = self.command.copy()
        self.log.status, self.log.reason = STOPPED, reason

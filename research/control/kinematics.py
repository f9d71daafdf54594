"""The controller's arm kinematics: pinocchio, loaded from the same MJCF text that MuJoCo simulates.

This is the *nominal* model: it knows nothing of the true robot's joint zero-point offsets, so it
is evaluated at encoder readings (or at commands) and its answers carry the calibration error.
All joints except the controlled arm joints are locked at zero (the torso is fixed, so the head
and the other arm do not move the end effector). Positions in metres, torso (= world) frame.
"""

from __future__ import annotations

import pathlib
import tempfile
from typing import Sequence

import numpy as np
import pinocchio as pin


class Kinematics:
    """Forward kinematics and Jacobian of one frame (a MJCF site) over the named arm joints."""

    def __init__(self, mjcf_xml: str, joints: Sequence[str], frame: str) -> None:
        full = _load_mjcf(mjcf_xml)
        missing = [j for j in joints if not full.existJointName(j)]
        if missing:
            raise ValueError(f"joints {missing} are not in the kinematics model; it has "
                             f"{list(full.names)[1:]}")
        locked = [full.getJointId(n) for n in list(full.names)[1:] if n not in joints]
        self.model = pin.buildReducedModel(full, locked, pin.neutral(full))
        if [self.model.names[i] for i in range(1, self.model.njoints)] != list(joints):
            raise ValueError(f"joint order of the model {list(self.model.names)[1:]} differs from {list(joints)}")
        if not self.model.existFrame(frame):
            raise ValueError(f"frame {frame!r} (an MJCF site) is not in the kinematics model")
        self.frame_id = self.model.getFrameId(frame)
        self.data = self.model.createData()
        self.lower = np.array(self.model.lowerPositionLimit, dtype=float)
        self.upper = np.array(self.model.upperPositionLimit, dtype=float)

    @property
    def nq(self) -> int:
        return self.model.nq

    def pose(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) m and rotation matrix (3, 3) of the frame in the torso frame at joints q (rad)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        placement = self.data.oMf[self.frame_id]
        return placement.translation.copy(), placement.rotation.copy()

    def pose_and_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position (3,), rotation (3, 3) and the (6, nq) Jacobian: rows 0-2 the frame origin's
        linear velocity (torso frame, m/rad), rows 3-5 its angular velocity in the torso frame."""
        q = np.asarray(q, dtype=float)
        jac = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, pin.LOCAL_WORLD_ALIGNED)
        pin.updateFramePlacement(self.model, self.data, self.frame_id)
        placement = self.data.oMf[self.frame_id]
        return placement.translation.copy(), placement.rotation.copy(), jac


def _load_mjcf(mjcf_xml: str) -> pin.Model:
    """A pinocchio model from MJCF text (pinocchio reads files only, so go through a temporary file)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "robot.xml"
        path.write_text(mjcf_xml)
        return pin.buildModelFromMJCF(str(path))

"""The controller (paper Sec. II-A, II-E): what the robot itself runs.

kinematics  pinocchio FK/Jacobian of the nominal (miscalibrated) model, from the world's MJCF
ik          NLopt SLSQP inverse kinematics, position + held orientation, judged by the residual
servo       the dual-rate servo of one arm: 10 Hz targets from estimates, 50 Hz velocity + IK commands
safety      the limits it never exceeds (joint range and speed, end-effector speed, workspace box)

The servo takes estimated offsets (m) from any source; the estimators are `research.evaluate.estimators`.
"""

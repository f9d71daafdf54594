"""The controller (paper Sec. II-A, II-E): what the robot itself runs.

kinematics  pinocchio FK/Jacobian of the nominal (miscalibrated) model, from the world's MJCF
ik          NLopt SLSQP inverse kinematics, position + held orientation, judged by the residual
servo       the dual-rate servo of one arm: 10 Hz targets from estimates, 50 Hz velocity + IK commands
safety      the limits it never exceeds (joint range and speed, end-effector speed, workspace box)
estimators  the estimator interface: oracle (true offset + noise) and the trained network
"""

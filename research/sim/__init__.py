"""The simulated world (paper Sec. II, III-A), read top-down:

- `config`: SceneConfig, every realism knob with a paper-like default.
- `world`: the MjSpec-built humanoid, tool, bench and ISO 1207 screws; names; `kinematics_xml` for pinocchio.
- `cameras`: the paper's cameras, crop intrinsics, opencv preprocessing, projection.
- `robot`: true robot vs controller (zero-point offsets, encoders, commands, position actuators).
- `randomize`: RobotInstance / GroupParams draws and their application to CPU or batched MJX models.
- `placement`: damped-least-squares IK of the tool tip on the slot, head aiming (CPU MuJoCo).
- `render`: classic OpenGL and MJX Warp batch renderers returning preprocessed uint8 views.

Frames: metres, radians; the torso frame is the world frame (torso fixed at the origin).
"""

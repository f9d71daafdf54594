"""Control config: the dual-rate servo (10 Hz estimator, 50 Hz IK) and its safety limits."""

from __future__ import annotations

from dataclasses import dataclass

from research._validate import require


# The protocol's stopping rule: these keys of `control` are the same for every model a table compares.
STOPPING_RULE = ("converge_threshold", "converge_ticks", "converge_on", "estimator_hz", "time_limit")
CONVERGE_ON = ("every", "median")  # what must be below the threshold: each recent estimate, or their median


@dataclass
class ControlConfig:
    """Rates in Hz, gains in 1/s, lengths in metres."""

    estimator_hz: float = 10.0
    control_hz: float = 50.0
    physics_dt: float = 0.002  # simulator step under the controller, s
    gain: float = 1.5  # P gain on (target - intermediate target), 1/s
    max_speed: float = 0.05  # end-effector speed limit, m/s
    inference_latency: float = 0.03  # simulated estimator latency, s
    reference: str = "command"  # the end effector that an estimate is subtracted from: "command" or "encoders"
    ik_tolerance: float = 1e-6  # IK position residual judged a success, m
    ik_restarts: int = 3  # extra solves from perturbed seeds when the residual is above tolerance
    ik_restart_spread: float = 0.1  # std of the seed perturbation of a restart, rad
    ik_rotation_weight: float = 0.1  # one radian of orientation error counts like this many metres
    max_joint_speed: float = 1.0  # joint command speed limit, rad/s
    workspace_half_size: float = 0.2  # box around the screw the tool may not leave, m
    workspace_floor: float = 0.005  # ... whose bottom is only this far below the tip-on-slot pose, m
    max_estimate: float = 0.18  # an estimate longer than this stops the motion: data.max_distance (0.15 m) + 20%, m
    # The stopping rule (an evaluation setting: the same for every model of a Table II, which states it).
    converge_threshold: float = 0.0005  # |estimated offset| below this, m ... (0: never converges, every trial
    #                                     runs to time_limit: a recording run for research.evaluate.stopping)
    converge_ticks: int = 5  # ... for this many consecutive estimates: converged (the only success there is)
    converge_on: str = "every"  # below the threshold: 'every' one of those estimates, or their 'median'
    time_limit: float = 15.0  # a trial still running after this long stops as a 'timeout' (a failure), s

    def stopping_rule_text(self) -> str:
        """When the servo has converged, in words (the keys of `STOPPING_RULE`)."""
        what = (f"|estimate| < {self.converge_threshold * 1e3:g} mm for {self.converge_ticks} consecutive "
                f"{self.estimator_hz:g} Hz estimates" if self.converge_on == "every" else
                f"the per-axis median of the last {self.converge_ticks} {self.estimator_hz:g} Hz estimates is "
                f"shorter than {self.converge_threshold * 1e3:g} mm")
        return (f"{what} (`control.converge_threshold`, `converge_ticks`, `converge_on`); a trial still running "
                f"after {self.time_limit:g} s (`control.time_limit`) is a timeout")

    def __post_init__(self) -> None:
        require(self.estimator_hz > 0, "control.estimator_hz", "must be > 0")
        require(self.control_hz >= self.estimator_hz, "control.control_hz", "must be >= estimator_hz")
        ratio = self.control_hz / self.estimator_hz
        require(abs(ratio - round(ratio)) < 1e-9, "control.control_hz",
                f"must be a whole multiple of estimator_hz, got {self.control_hz} / {self.estimator_hz}")
        require(0 < self.physics_dt <= 1.0 / self.control_hz, "control.physics_dt",
                "must be > 0 and at most one control period")
        steps = 1.0 / (self.control_hz * self.physics_dt)
        require(abs(steps - round(steps)) < 1e-6, "control.physics_dt",
                f"must divide the control period 1/control_hz, got {self.physics_dt}")
        require(self.gain > 0, "control.gain", f"must be > 0, got {self.gain}")
        require(self.max_speed > 0, "control.max_speed", "must be > 0")
        require(0 <= self.inference_latency < 1.0 / self.estimator_hz, "control.inference_latency",
                "must be in [0, one estimator period)")
        require(self.reference in ("command", "encoders"), "control.reference",
                f"must be 'command' or 'encoders', got {self.reference!r}")
        require(self.ik_tolerance > 0, "control.ik_tolerance", f"must be > 0, got {self.ik_tolerance}")
        require(self.ik_restarts >= 0, "control.ik_restarts", f"must be >= 0, got {self.ik_restarts}")
        require(self.ik_restart_spread > 0, "control.ik_restart_spread", "must be > 0")
        require(self.ik_rotation_weight > 0, "control.ik_rotation_weight", "must be > 0")
        require(self.max_joint_speed > 0, "control.max_joint_speed", "must be > 0")
        require(self.workspace_half_size > 0, "control.workspace_half_size", "must be > 0")
        require(0 <= self.workspace_floor <= self.workspace_half_size, "control.workspace_floor",
                f"must be in [0, workspace_half_size], got {self.workspace_floor}")
        require(self.max_estimate > 0, "control.max_estimate", "must be > 0")
        require(0 <= self.converge_threshold < self.max_estimate, "control.converge_threshold",
                f"must be in [0, max_estimate = {self.max_estimate}) m, got {self.converge_threshold}")
        require(self.converge_on in CONVERGE_ON, "control.converge_on",
                f"must be one of {CONVERGE_ON}, got {self.converge_on!r}")
        require(self.converge_ticks >= 1, "control.converge_ticks", f"must be >= 1, got {self.converge_ticks}")
        require(self.time_limit > 0, "control.time_limit", "must be > 0")
        require(self.converge_ticks / self.estimator_hz < self.time_limit, "control.converge_ticks",
                f"{self.converge_ticks} estimates at {self.estimator_hz:g} Hz take longer than control.time_limit "
                f"({self.time_limit:g} s): no trial could converge")

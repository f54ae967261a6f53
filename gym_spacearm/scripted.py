"""A scripted (not learned) approach-grasp-lift controller for ``control_mode="ee_delta"``.

It proves that the task is solvable with the environment's physics and success criteria: it moves
the gripper above the cube with its closing axis aligned to a pair of cube faces, descends until the
gripper centre is at the cube's centre, closes, and pulls the cube off the velcro along the lift axis.
It reads the base environment's measured state (``env.unwrapped.last_frame``), not the observation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gym_spacearm.rewards import LIFT_AXIS

PHASES: tuple[str, ...] = ("pre_grasp", "descend", "close", "lift", "hold")


@dataclass
class ScriptedGraspPolicy:
    """Proportional end-effector controller with a five-phase state machine.

    :param env: the environment (any wrapper of :class:`~gym_spacearm.env.SpaceArmGraspEnv`).
    :param hover: height (m) above the cube centre of the pre-grasp pose.
    :param gain: fraction of the remaining position error commanded per step.
    :param tolerance: position error (m) that ends the pre-grasp and descend phases.
    :param close_steps: steps of closing before lifting.
    :param lift_to: lift target (m) above the cube's start along the lift axis.
    """

    env: object
    hover: float = 0.08
    gain: float = 0.35
    tolerance: float = 0.006
    close_steps: int = 12
    lift_to: float = 0.15

    def __post_init__(self) -> None:
        self.base = self.env.unwrapped
        self.reset()

    def reset(self) -> None:
        """Start a new episode in the pre-grasp phase."""
        self.phase = "pre_grasp"
        self._steps_in_phase = 0
        self._lift_target = None

    def __call__(self, observation=None) -> np.ndarray:
        """The next action, a ``(7,)`` array in [-1, 1]."""
        f = self.base.last_frame
        cc = self.base.control_config
        target = f["p_obj"].copy()
        grip = 1.0
        if self.phase == "pre_grasp":
            target[LIFT_AXIS] += self.hover
        elif self.phase in ("close", "lift", "hold"):
            grip = -1.0
        if self.phase in ("lift", "hold"):
            if self._lift_target is None:
                self._lift_target = f["p_mid"].copy()
                self._lift_target[LIFT_AXIS] = self.base._state.object_start[LIFT_AXIS] + self.lift_to
            target = self._lift_target
        error = target - f["p_mid"]
        translation = np.clip(self.gain * error / cc.max_translation, -1.0, 1.0)
        rotation = np.clip(self.gain * self._rotation_error(f) / cc.max_rotation, -1.0, 1.0)
        if self.phase in ("close", "lift", "hold"):
            rotation[:] = 0.0
        self._advance(float(np.linalg.norm(error)), f)
        return np.concatenate([translation, rotation, [grip]]).astype(np.float32)

    def _rotation_error(self, f) -> np.ndarray:
        """World-frame rotation vector that points the gripper down and squares it to the cube."""
        approach, closing = f["approach_axis"], f["closing_axis"]
        down = np.zeros(3)
        down[LIFT_AXIS] = -1.0
        tilt = np.cross(approach, down)
        # Yaw: align the closing axis with the nearest cube face normal in the plane (90 deg symmetry).
        obj_yaw = math.atan2(f["obj_x_axis"][1], f["obj_x_axis"][0])
        grip_yaw = math.atan2(closing[1], closing[0])
        yaw_error = (obj_yaw - grip_yaw + math.pi / 4) % (math.pi / 2) - math.pi / 4
        tilt[LIFT_AXIS] += yaw_error
        return tilt

    def _advance(self, error: float, f) -> None:
        self._steps_in_phase += 1
        nxt = None
        if self.phase == "pre_grasp" and error < self.tolerance:
            nxt = "descend"
        elif self.phase == "descend" and error < self.tolerance:
            nxt = "close"
        elif self.phase == "close" and self._steps_in_phase >= self.close_steps:
            nxt = "lift"
        elif self.phase == "lift" and error < self.tolerance:
            nxt = "hold"
        if nxt is not None:
            self.phase, self._steps_in_phase = nxt, 0

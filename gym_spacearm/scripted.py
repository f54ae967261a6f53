"""A scripted (not learned) approach-grasp-lift controller for ``control_mode="ee_delta"``.

It proves that every task variant is solvable with the environment's physics, speed limit and
success criteria. It tracks the object (leading it by its measured velocity, so a drifting object
is met where it will be), points the gripper straight down with its closing axis squared to the
cube's faces as seen from above (a tumbling cube is squared by the squeeze), hovers above it,
descends until the gripper centre is at the cube's centre, closes, and carries the cube
``lift_to`` along the lift axis. It reads the base environment's measured state
(``env.unwrapped.last_frame``), not the observation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gym_spacearm.ik import rotation_error
from gym_spacearm.rewards import LIFT_AXIS
from gym_spacearm.vecmath import cross3

PHASES: tuple[str, ...] = ("pre_grasp", "descend", "close", "lift", "hold")


def grasp_frame(closing: np.ndarray, obj_x: np.ndarray, obj_z: np.ndarray) -> np.ndarray:
    """The target gripper frame ``(3, 3)`` (columns: closing, approach x closing, approach): pointing
    straight down (a top-down grasp keeps the arm clear of its joint limits whatever the tumble),
    its closing axis along the horizontal part of the cube face normal nearest the current closing
    axis (a tilted cube is squared by the squeeze itself)."""
    approach = np.zeros(3)
    approach[LIFT_AXIS] = -1.0
    normals = np.array([obj_x, cross3(obj_z, obj_x), obj_z])          # (3, 3): rows are cube axes
    flat = normals - np.outer(normals @ approach, approach)               # their horizontal parts
    length = np.linalg.norm(flat, axis=1)
    score = np.abs(flat @ closing) / np.maximum(length, 1e-9) * (length > 0.3)
    j = int(np.argmax(score))
    target_closing = np.sign(flat[j] @ closing) * flat[j] / max(length[j], 1e-9)
    return np.column_stack([target_closing, cross3(approach, target_closing), approach])


@dataclass
class ScriptedGraspPolicy:
    """Proportional end-effector controller with a five-phase state machine.

    :param env: the environment (any wrapper of :class:`~gym_spacearm.env.SpaceArmGraspEnv`).
    :param hover: distance (m) from the cube centre, back along the approach axis, of the pre-grasp pose.
    :param gain: fraction of the remaining position error commanded per step.
    :param rotation_gain: fraction of the remaining rotation error commanded per step.
    :param lead: s, how far ahead the object's measured velocity is extrapolated.
    :param tolerance: position error (m) that ends the pre-grasp and descend phases.
    :param close_steps: steps of closing before lifting.
    :param lift_to: carry target (m) along the lift axis from where the grasp closed.
    """

    env: object
    hover: float = 0.08
    gain: float = 0.35
    rotation_gain: float = 0.35
    lead: float = 0.1
    tolerance: float = 0.006
    close_steps: int = 30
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
        cc, dt = self.base.control_config, self.base.control_dt
        approach, closing = f["approach_axis"], f["closing_axis"]
        current = np.column_stack([closing, cross3(approach, closing), approach])
        target_frame = grasp_frame(closing, f["obj_x_axis"], f["obj_z_axis"])
        target = f["p_obj"] + self.lead * f["obj_linvel"]
        grip = 1.0
        if self.phase == "pre_grasp":
            target = target - self.hover * target_frame[:, 2]          # above it along the approach axis
        elif self.phase in ("close", "lift", "hold"):
            grip = -1.0
        if self.phase in ("lift", "hold"):
            if self._lift_target is None:
                self._lift_target = f["p_mid"].copy()
                self._lift_target[LIFT_AXIS] += self.lift_to
            target = self._lift_target
        error = target - f["p_mid"]
        translation = self.gain * error / (cc.max_speed * dt)
        translation /= max(1.0, float(np.linalg.norm(translation)))
        rotation = self.rotation_gain * rotation_error(current, target_frame) / (cc.max_angular_speed * dt)
        rotation /= max(1.0, float(np.linalg.norm(rotation)))
        if self.phase in ("close", "lift", "hold"):
            rotation[:] = 0.0
        self._advance(float(np.linalg.norm(error)))
        return np.concatenate([translation, rotation, [grip]]).astype(np.float32)

    def _advance(self, error: float) -> None:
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


def scripted_observations(episodes: int, seed: int = 0, **env_kwargs) -> list[dict[str, np.ndarray]]:
    """The raw ``Dict`` observations of ``episodes`` scripted approach-grasp-lift episodes (seeds
    ``seed, seed + 1, ...``): the same states for every model that is measured on them.

    :param env_kwargs: arguments of ``SpaceArmGrasp-v1`` (``variant``, ...).
    """
    import gymnasium as gym

    env = gym.make("SpaceArmGrasp-v1", obs_mode="dict", **env_kwargs)
    policy = ScriptedGraspPolicy(env)
    observations = []
    for episode in range(episodes):
        obs, _ = env.reset(seed=seed + episode)
        policy.reset()
        done = False
        while not done:
            observations.append(obs)
            obs, _, terminated, truncated, _ = env.step(policy())
            done = terminated or truncated
    env.close()
    return observations

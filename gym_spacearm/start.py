"""The start state of an episode: where the arm and the object begin, drawn per world.

Each world owns a ``numpy.random.Generator`` (seeded as Gymnasium seeds an env), so that world
``i`` of an N-world engine draws exactly what a single environment with the same seed draws.
:func:`draw_start` makes one world's draws in a fixed order; the engine writes the drawn starts
of every resetting world into the simulator at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from gym_spacearm.checks import check_fields
from gym_spacearm.control import N_ARM_JOINTS
from gym_spacearm.microgravity import Conditions, MicrogravityConfig, draw_conditions, initial_velocity

#: Height (m, world z) of the velcro pad's top surface.
PAD_TOP = 0.115

#: Where an object may start (m, world x and y): over the locker's top (the MJCF's ``locker`` geom,
#: centre x 0.55, half sizes 0.2 and 0.28; ``tests/test_env_api.py`` checks them against the model).
#: A start outside it would leave the object beyond the workspace, an episode that cannot succeed.
#: Yaw (rad) up to a half turn, the home posture's noise (rad) up to 0.5.
START_BOUNDS: dict[str, tuple[float, float]] = {
    "object_x": (0.35, 0.75), "object_y": (-0.28, 0.28), "object_yaw": (0.0, math.pi), "joint_noise": (0.0, 0.5),
}


@dataclass(frozen=True)
class ResetConfig:
    """Randomisation of the start state."""

    object_x: tuple[float, float] = (0.42, 0.62)   # m, range of the object centre on the locker
    object_y: tuple[float, float] = (-0.18, 0.18)  # m
    object_yaw: float = 0.3                        # rad, yaw drawn from [-object_yaw, object_yaw]
    joint_noise: float = 0.05                      # rad, uniform noise on the home arm posture
    # A free object (floating, drifting) starts at a uniformly random orientation: in microgravity
    # nothing keeps it upright. False: upright with the yaw above, as the velcro-mounted one always is.
    free_orientation: bool = True

    def __post_init__(self) -> None:
        check_fields(self, bounds=START_BOUNDS, bounded_range=("object_x", "object_y"),
                     bounded=("object_yaw", "joint_noise"), flag=("free_orientation",))


@dataclass(frozen=True)
class StartDraw:
    """One world's draws for a reset.

    :param conditions: the episode's conditions (variant, kind, scales, drift, tumble).
    :param joint_noise: ``(7,)`` rad, added to the home arm posture.
    :param object_xy: ``(2,)`` m, the object centre over the locker.
    :param object_quat: ``(4,)`` the object's orientation ``(w, x, y, z)``: a yaw about the locker
        normal (the velcro mount, or ``free_orientation=False``), else uniformly random.
    :param object_velocity: ``(6,)`` the free joint's initial velocity ``[linear m/s, angular rad/s]``.
    """

    conditions: Conditions
    joint_noise: np.ndarray
    object_xy: tuple[float, float]
    object_quat: tuple[float, float, float, float]
    object_velocity: np.ndarray


def draw_start(rng: np.random.Generator, variants: tuple[str, ...], kind: int | None,
               microgravity: MicrogravityConfig, reset: ResetConfig,
               options: Mapping[str, Any] | None = None) -> StartDraw:
    """Draw one world's start, in a fixed order (conditions, joint noise, yaw, x, y, velocity, free
    orientation: each drawn whatever the variant, so that the stream does not depend on it)."""
    c = draw_conditions(rng, variants, kind, microgravity, options)
    noise = rng.uniform(-reset.joint_noise, reset.joint_noise, N_ARM_JOINTS)
    yaw = rng.uniform(-reset.object_yaw, reset.object_yaw)
    xy = (rng.uniform(*reset.object_x), rng.uniform(*reset.object_y))
    velocity = initial_velocity(rng, c)
    random_quat = rng.normal(size=4)
    random_quat /= max(float(np.linalg.norm(random_quat)), 1e-12)    # uniform on SO(3)
    if reset.free_orientation and c.variant != "velcro":
        quat = tuple(float(v) for v in random_quat)
    else:
        quat = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
    return StartDraw(c, noise, xy, quat, velocity)


def half_height(quat: tuple[float, float, float, float], side: float) -> float:
    """m: how far a cube of ``side`` (m) at orientation ``quat`` ``(w, x, y, z)`` reaches below its
    centre along the locker normal (world z): ``side / 2`` upright, up to ``side * sqrt(3) / 2``."""
    w, x, y, z = quat
    row = (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y))  # world z in the cube's axes
    return side / 2.0 * sum(abs(v) for v in row)

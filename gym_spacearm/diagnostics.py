"""Measurements of the task's physics and of its solvability, for the tests and the docs' figures.

Each function runs the real environment; ``python examples/microgravity_report.py`` prints them all
(the figures quoted in docs/environment.md), and ``tests/test_physics.py`` / ``tests/test_scripted.py``
assert on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from gym_spacearm.rewards import LIFT_AXIS
from gym_spacearm.scripted import ScriptedGraspPolicy

#: A point out of the arm's way, in mid-air above the locker's far corner (m).
CLEAR_OF_EVERYTHING = np.array([0.85, -0.5, 0.6])


def place_object(env, pos: np.ndarray, linvel: np.ndarray, angvel: np.ndarray) -> None:
    """Put the object of ``env`` (any wrapper of the base env) at ``pos`` (m), upright, with the
    given linear (m/s) and angular (rad/s) velocity, and recompute the derived state."""
    base = env.unwrapped
    d, a, v = base.data, base.index.obj_qadr, base.index.obj_dadr
    d.qpos[a:a + 3] = pos
    d.qpos[a + 3:a + 7] = (1.0, 0.0, 0.0, 0.0)
    d.qvel[v:v + 3] = linvel
    d.qvel[v + 3:v + 6] = angvel
    mujoco.mj_forward(base.model, d)
    base.remeasure()


def drag_time_constants(env, kind: str, speed: float = 0.05, spin: float = 1.0,
                        seconds: float = 8.0) -> tuple[float, float]:
    """Effective linear and angular time constants (s) of a free cube of ``kind`` in the cabin air
    of ``env``: the ``tau`` of ``v(T) = v(0) exp(-T / tau)`` over ``seconds``, starting from
    ``speed`` (m/s) and ``spin`` (rad/s), in mid-air with nothing to touch, the arm holding still
    (stepped through the env, so the air acts wherever the env's ``air_drag`` puts it). 8 s: one episode."""
    env.reset(seed=0, options={"object_kind": kind, "variant": "floating", "mass_scale": 1.0})
    place_object(env, CLEAR_OF_EVERYTHING, np.array([speed, 0.0, 0.0]), np.array([0.0, 0.0, spin]))
    base = env.unwrapped
    d, v = base.data, base.index.obj_dadr
    hold = np.zeros(env.action_space.shape, dtype=np.float32)
    hold[-1] = 1.0    # gripper open
    steps = round(seconds / base.control_dt)
    for _ in range(steps):
        base.step(hold)
    seconds = steps * base.control_dt
    if d.ncon:
        raise RuntimeError("the cube touched something during the drag measurement")
    return (-seconds / math.log(d.qvel[v] / speed), -seconds / math.log(d.qvel[v + 5] / spin))


def pull_off_force(env, kind: str, rate: float = 2.0, release: float = 0.002, mass_scale: float = 1.0) -> float:
    """The force (N) along the lift axis at which a velcro-mounted cube of ``kind`` comes free,
    pulled with a force ramping at ``rate`` (N/s) until it has moved ``release`` (m); its mass is the
    kind's times ``mass_scale``."""
    env.reset(seed=0, options={"object_kind": kind, "variant": "velcro", "mass_scale": mass_scale})
    base = env.unwrapped
    m, d, body = base.model, base.data, base.index.obj_body
    start = d.xpos[body, LIFT_AXIS]
    step = 0
    while d.xpos[body, LIFT_AXIS] - start < release:
        step += 1
        if step > 200_000:
            raise RuntimeError("the cube did not come free")
        d.xfrc_applied[body, LIFT_AXIS] = rate * step * m.opt.timestep
        mujoco.mj_step(m, d)
    force = float(d.xfrc_applied[body, LIFT_AXIS])
    d.xfrc_applied[body] = 0.0
    return force


@dataclass
class ScriptedOutcome:
    """One scripted episode: the step each flag first fired (absent if never) and the last info."""

    first: dict[str, int] = field(default_factory=dict)
    info: dict = field(default_factory=dict)


def run_scripted(env, seed: int, options: dict | None = None) -> ScriptedOutcome:
    """Roll :class:`~gym_spacearm.scripted.ScriptedGraspPolicy` out for one episode of ``env``
    (made with ``gymnasium.make``, so ``env.spec.max_episode_steps`` is set)."""
    policy = ScriptedGraspPolicy(env)
    env.reset(seed=seed, options=options)
    out = ScriptedOutcome()
    for step in range(env.spec.max_episode_steps):
        _, _, terminated, truncated, out.info = env.step(policy())
        for key in ("approached", "grasped", "lifted"):
            if out.info[key]:
                out.first.setdefault(key, step)
        if terminated or truncated:
            break
    return out


@dataclass
class ExpertRates:
    """The scripted expert in one named condition: episodes run, lifted, and the peaks over them.

    :param peak_contact_speed: m/s, the fastest contact point over every episode.
    :param median_peak_contact_speed: m/s, the median over episodes of each one's fastest contact point.
    :param median_peak_pad_force: N, the median over episodes of each one's peak pad force.
    """

    condition: str
    episodes: int
    lifted: int
    peak_contact_speed: float
    median_peak_contact_speed: float
    median_peak_pad_force: float

    @property
    def lift_rate(self) -> float:
        return self.lifted / self.episodes


def expert_rates(condition: str, episodes: int, seed: int = 0, batch: int = 32) -> ExpertRates:
    """Run :class:`~gym_spacearm.scripted.ScriptedGraspPolicy` for ``episodes`` episodes of a named
    condition (:data:`gym_spacearm.conditions.CONDITIONS`), one episode per world of a vector env of
    up to ``batch`` worlds, seeded ``seed, seed + 1, ...``; an episode counts as lifted when its
    ``lifted`` flag held at some step."""
    from gym_spacearm.conditions import CONDITIONS
    from gym_spacearm.vector import SpaceArmGraspVectorEnv

    lifted, speeds, pad_forces = 0, [], []
    for start in range(0, episodes, batch):
        n = min(batch, episodes - start)
        env = SpaceArmGraspVectorEnv(n, obs_mode="dict", **CONDITIONS[condition].env_kwargs())
        experts = [ScriptedGraspPolicy(world) for world in env.worlds]
        env.reset(seed=seed + start)
        active, got = np.ones(n, dtype=bool), np.zeros(n, dtype=bool)
        while active.any():       # each world's first episode (a world that ends resets: not counted)
            _, _, terminated, truncated, info = env.step(np.stack([expert() for expert in experts]))
            ending = (terminated | truncated) & active
            last = info.get("final_info", info) if ending.any() else info
            got |= np.where(ending, last["lifted"], info["lifted"]) & active
            for i in np.flatnonzero(ending):
                speeds.append(float(last["peak_contact_speed"][i]))
                pad_forces.append(float(last["peak_pad_force"][i]))
            active &= ~ending
        lifted += int(got.sum())
        env.close()
    return ExpertRates(condition, episodes, lifted, max(speeds), float(np.median(speeds)), float(np.median(pad_forces)))

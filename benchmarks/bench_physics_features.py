"""What each physics feature of SpaceArmGrasp-v1 costs: ``mj_step`` throughput with it, without it.

The scene is timed from a state the task spends its time in (the scripted expert holding the cube
between the pads, every contact of a grasp active): ``mj_step`` from that state, restored every
``--steps-per-restore`` steps, once with the task's model as the environment builds it and once
per feature changed. Each row is the ratio of the feature's time to the task's, measured in this
run (> 1: the variant costs more). The cabin air on the object alone is the engine's own work, so
its row times the engine's control step with ``air_drag="object"`` against ``"none"``.

    python benchmarks/bench_physics_features.py                 # about a minute on two cores
"""

from __future__ import annotations

import argparse
import copy
import time
from typing import Callable

import gymnasium as gym
import mujoco
import numpy as np

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
from gym_spacearm.microgravity import MicrogravityConfig
from gym_spacearm.scripted import ScriptedGraspPolicy
from gym_spacearm.vector import SpaceArmGraspVectorEnv


def grasp_state(seed: int = 0) -> tuple[mujoco.MjModel, np.ndarray, np.ndarray, np.ndarray]:
    """The env's model and its ``(qpos, qvel, ctrl)`` with the expert holding the cube (in the lift)."""
    env = gym.make("SpaceArmGrasp-v1", obs_mode="dict", variant="floating", object_kind="tool_box")
    expert = ScriptedGraspPolicy(env)
    env.reset(seed=seed)
    for _ in range(400):
        env.step(expert())
        if expert.phase == "hold":
            break
    base = env.unwrapped
    if expert.phase != "hold" or base.data.ncon < 4:
        raise RuntimeError("the expert did not reach a held grasp to time from")
    return base.model, base.data.qpos.copy(), base.data.qvel.copy(), base.data.ctrl.copy()


def steps_per_second(model: mujoco.MjModel, state: tuple[np.ndarray, np.ndarray, np.ndarray], steps: int,
                     restore: int) -> float:
    """``mj_step`` rate of ``model`` from ``state``, restored every ``restore`` steps."""
    data = mujoco.MjData(model)
    qpos, qvel, ctrl = state
    done, start = 0, time.perf_counter()
    while done < steps:
        data.qpos[:], data.qvel[:], data.ctrl[:] = qpos, qvel, ctrl
        mujoco.mj_forward(model, data)
        mujoco.mj_step(model, data, nstep=restore)
        done += restore
    return done / (time.perf_counter() - start)


def variants(model: mujoco.MjModel) -> dict[str, Callable[[mujoco.MjModel], None]]:
    """Feature name -> how to change the task's model to do without it (or, for MuJoCo's fluid
    model on every body, with it)."""
    pads = [model.geom(name).id for name in ("left_pad", "right_pad")]

    def fluid_everywhere(m):
        air = MicrogravityConfig()
        m.opt.density, m.opt.viscosity = air.air_density, air.air_viscosity

    def pyramidal(m):
        m.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL

    def no_torsion(m):
        m.geom_condim[pads] = 3

    def no_sensors(m):
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_SENSOR

    def no_contacts(m):
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT

    return {"MuJoCo's fluid model on every body (the cabin air before v1)": fluid_everywhere,
            "pyramidal friction cones instead of elliptic": pyramidal,
            "pads without torsional friction (condim 3, not 4)": no_torsion,
            "sensors off (the pad, gripper and cabin contact sensors)": no_sensors,
            "contacts off (no grasp at all: the floor of the cost)": no_contacts}


def engine_step_rate(air_drag: str, num_envs: int, steps: int) -> float:
    """Control steps per second (world-steps: ``num_envs`` per call) of the vector env holding still."""
    env = SpaceArmGraspVectorEnv(num_envs, variant="floating", microgravity_config=MicrogravityConfig(air_drag=air_drag))
    env.reset(seed=0)
    action = np.zeros((num_envs, 7), dtype=np.float32)
    for _ in range(20):
        env.step(action)
    start = time.perf_counter()
    for _ in range(steps):
        env.step(action)
    return steps * num_envs / (time.perf_counter() - start)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="mj_step calls per measurement")
    parser.add_argument("--steps-per-restore", type=int, default=100, help="steps between restores of the state")
    parser.add_argument("--engine-steps", type=int, default=2_000, help="control steps per engine measurement")
    args = parser.parse_args(argv)
    model, *state = grasp_state()
    print(f"mujoco {mujoco.__version__}; mj_step from a held grasp, the best of 3 runs of {args.steps:,} steps "
          "each, the task's model and the variant interleaved")
    print("| feature | mj_step/s (the task's model beside it) | time / the task's |")
    print("|---|---|---|")
    for name, change in variants(model).items():
        changed = copy.deepcopy(model)
        change(changed)
        base = rate = 0.0
        for _ in range(3):
            base = max(base, steps_per_second(model, state, args.steps, args.steps_per_restore))
            rate = max(rate, steps_per_second(changed, state, args.steps, args.steps_per_restore))
        print(f"| {name} | {rate:,.0f} ({base:,.0f}) | {base / rate:.2f} |")
    for n in (1, 16):
        # the best of three, interleaved: the difference is small against the machine's noise
        rates = {mode: 0.0 for mode in ("object", "none")}
        for _ in range(3):
            for mode in rates:
                rates[mode] = max(rates[mode], engine_step_rate(mode, n, args.engine_steps))
        with_air, without = rates["object"], rates["none"]
        print(f"| cabin air on the object alone, the engine's control step, {n} world{'s' * (n > 1)} | "
              f"{with_air:,.0f} steps/s | {without / with_air:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

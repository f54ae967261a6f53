"""Print the microgravity physics and the scripted expert's rates per variant (docs/environment.md).

    python examples/microgravity_report.py                 # 100 scripted episodes per variant
    python examples/microgravity_report.py --episodes 20   # quicker

Every figure is measured on the real environment by :mod:`gym_spacearm.diagnostics`: the cabin
air's drag time constants per object kind, the velcro pull-off force per kind, and the scripted
expert's approach / grasp / lift rates, median step of the lift, peak contact-point speed and median peak
pad force in each variant (seeds 1000, 1001, ...).
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
from gym_spacearm.diagnostics import drag_time_constants, pull_off_force, run_scripted
from gym_spacearm.env import MAX_EPISODE_STEPS
from gym_spacearm.microgravity import VARIANTS, MicrogravityConfig
from gym_spacearm.objects import OBJECT_KINDS


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=100, help="scripted episodes per variant")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    cfg = MicrogravityConfig()

    env = gym.make("SpaceArmGrasp-v1", obs_mode="dict")
    seconds = MAX_EPISODE_STEPS * env.unwrapped.control_dt      # one episode
    print(f"| kind | mass (kg) | drift tau at 0.05 m/s (s) | spin tau at 1 rad/s (s) | kept over {seconds:g} s "
          f"| velcro pull-off (N) | mass x {cfg.velcro_hold_acceleration:g} m/s^2 (N) |")
    print("|---|---|---|---|---|---|---|")
    for kind in OBJECT_KINDS:
        tau_lin, tau_ang = drag_time_constants(env, kind.name, seconds=seconds)
        pull = pull_off_force(env, kind.name)
        kept = f"{np.exp(-seconds / tau_lin):.2%} / {np.exp(-seconds / tau_ang):.2%}"
        print(f"| {kind.name} | {kind.mass:.2f} | {tau_lin:,.0f} | {tau_ang:,.0f} | {kept} | {pull:.2f} "
              f"| {kind.mass * cfg.velcro_hold_acceleration:.2f} |")
    env.close()

    print(f"\nScripted expert, {args.episodes} episodes per variant (seeds 1000-{999 + args.episodes}):\n")
    print("| variant | approached | grasped | lifted | held at the end | median lift step "
          "| max peak speed (m/s) | median peak pad force (N) |")
    print("|---|---|---|---|---|---|---|---|")
    for variant in VARIANTS:
        env = gym.make("SpaceArmGrasp-v1", obs_mode="dict", variant=variant)
        outcomes = [run_scripted(env, 1000 + i) for i in range(args.episodes)]
        env.close()
        rate = {k: np.mean([k in o.first for o in outcomes]) for k in ("approached", "grasped", "lifted")}
        held = np.mean([bool(o.info["lifted"]) for o in outcomes])
        steps = [o.first["lifted"] for o in outcomes if "lifted" in o.first]
        speed = max(o.info["peak_contact_speed"] for o in outcomes)
        force = np.median([o.info["peak_pad_force"] for o in outcomes])
        print(f"| {variant} | {rate['approached']:.0%} | {rate['grasped']:.0%} | {rate['lifted']:.0%} "
              f"| {held:.0%} | {np.median(steps) if steps else float('nan'):.0f} | {speed:.3f} | {force:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

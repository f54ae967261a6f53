"""Print the microgravity physics and the scripted expert's rates per named condition (docs/environment.md).

    python examples/microgravity_report.py                 # 100 scripted episodes per condition
    python examples/microgravity_report.py --episodes 20   # quicker

Every figure is measured on the real environment by :mod:`gym_spacearm.diagnostics`: the cabin
air's drag time constants per object kind, the velcro pull-off force per kind, and the scripted
expert's lift rate, peak contact-point speed (the largest and the median of the episodes' peaks)
and median peak pad force in each condition of :mod:`gym_spacearm.conditions` (seeds 1000, 1001, ...).
"""

from __future__ import annotations

import argparse
import sys

import gymnasium as gym
import numpy as np

import gym_spacearm  # noqa: F401  (registers SpaceArmGrasp-v1)
from gym_spacearm.conditions import CONDITIONS
from gym_spacearm.diagnostics import drag_time_constants, expert_rates, pull_off_force
from gym_spacearm.env import MAX_EPISODE_STEPS
from gym_spacearm.microgravity import MicrogravityConfig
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

    print(f"\nScripted expert, {args.episodes} episodes per condition (seeds 1000-{999 + args.episodes}):\n")
    print("| condition | held out | lifted | peak contact-point speed, max / median (m/s) "
          "| median peak pad force (N) |")
    print("|---|---|---|---|---|")
    for name, condition in CONDITIONS.items():
        r = expert_rates(name, args.episodes, seed=1000)
        print(f"| {name} | {'yes' if condition.held_out else 'no'} | {r.lift_rate:.0%} "
              f"| {r.peak_contact_speed:.3f} / {r.median_peak_contact_speed:.3f} | {r.median_peak_pad_force:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

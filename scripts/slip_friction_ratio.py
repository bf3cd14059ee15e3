"""How far up its friction cone a fast-moving MuJoCo foot is: the evidence behind the env's slip rule.

For every control step in which a loaded foot (> 10 N) of a MuJoCo walker moves along the ground faster than
``SLIP_SPEED``, the ratio |F_x| / μ F_y of its contact force; printed as percentiles, per rule and env:

    python scripts/slip_friction_ratio.py [--episodes 30] [--first-seed 100]

A foot that really slides sits on its cone (ratio 1); a landing foot that MuJoCo's soft contact brings to rest
over a few milliseconds moves as fast far inside it. ``biped_envs.envs.mujoco_walker.SLIP_FRICTION_FRACTION``
separates the two.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines
from biped_envs.envs.mujoco_walker import SLIP_SPEED
from biped_envs.evaluation import run_episode

CASES = (("passive", "biped_envs/FootedWalkerWalk-v0"), ("thesis", "biped_envs/FootedWalkerRecover-v0"))


def friction_ratios(rule: str, env_id: str, seeds: range) -> np.ndarray:
    env = gym.make(env_id)
    policy = rule_baselines.make(rule, env)
    mu = env.unwrapped.params.friction
    ratios = []

    def note_fast_feet(*_) -> None:
        ratios.extend(abs(c.tangential_force) / (mu * c.normal_force) for c in env.unwrapped._contacts
                      if c.in_contact and c.normal_force > 10.0 and c.slip_speed > SLIP_SPEED)

    for seed in seeds:
        run_episode(env, policy, seed, on_step=note_fast_feet)
    return np.array(ratios)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--episodes", type=int, default=30)
    parser.add_argument("--first-seed", type=int, default=100)
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    print(f"|F_x| / mu F_y of loaded feet faster than {SLIP_SPEED} m/s, seeds {seeds.start}…{seeds.stop - 1}:")
    print("  rule / env: steps; 5 25 50 75 95th percentiles")
    for rule, env_id in CASES:
        ratios = friction_ratios(rule, env_id, seeds)
        percentiles = " ".join(f"{q:.3f}" for q in np.percentile(ratios, [5, 25, 50, 75, 95])) if ratios.size else "–"
        print(f"  {rule} / {env_id.split('/')[-1]}: {ratios.size}; {percentiles}", flush=True)


if __name__ == "__main__":
    main()

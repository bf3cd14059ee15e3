"""Step rate of the MuJoCo walker envs against Gymnasium's Walker2d-v5, measured in the same run.

Each env is made with ``gym.make`` (with its default wrappers) and stepped ``--steps`` times with random actions
(resetting on termination or truncation, as training does); the rate is steps per second of this process's CPU
time (``time.process_time``: on a shared machine wall time also counts the waits for a core), the best of
``--repeats`` runs (other work on the machine only ever slows a run down), and the ratio is against Walker2d-v5's
rate, measured the same way, between the same runs.

    python scripts/bench_mujoco.py [--steps 3000] [--ids biped_envs/FootedWalkerWalk-v0 ...]
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

from biped_envs.envs.mujoco_ids import MUJOCO_ENVS, register_mujoco_envs

REFERENCE = "Walker2d-v5"


def step_rate(env_id: str, steps: int, seed: int = 0) -> float:
    """Steps per CPU second of ``gym.make(env_id).step`` under random actions, resets included."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(steps)]
    start = time.process_time()
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    elapsed = time.process_time() - start
    env.close()
    return steps / elapsed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--ids", nargs="*", default=sorted(MUJOCO_ENVS))
    args = parser.parse_args()
    register_mujoco_envs()
    step_rate(REFERENCE, 200)  # warm-up: imports, first compilation of anything lazy
    rates = {env_id: 0.0 for env_id in [REFERENCE, *args.ids]}
    for _ in range(args.repeats):  # interleaved, so that a busy spell slows every env alike
        for env_id in rates:
            rates[env_id] = max(rates[env_id], step_rate(env_id, args.steps))
    reference = rates.pop(REFERENCE)
    print(f"{REFERENCE:40s}{reference:10.0f} steps/s")
    ratios = []
    for env_id, rate in rates.items():
        ratios.append(rate / reference)
        print(f"{env_id:40s}{rate:10.0f} steps/s  {rate / reference:5.2f}×")
    print(f"{'min / median ratio':40s}{min(ratios):10.2f}× {np.median(ratios):5.2f}×")


if __name__ == "__main__":
    main()

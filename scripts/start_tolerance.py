"""The start's tolerance to action noise (issue 15): the thesis rule on CompassGaitStart with Gaussian noise of
std ``--noise`` (normalised action units) added to every action, rigid feet against sliding and rolling ones.

    python scripts/start_tolerance.py --noise 0.05 --seeds 1000 1049

Prints, for each ``foot_contact``, the success rate over the seeds and the fall reasons. The noise generator is
seeded by the episode seed, so both contact models see the same noise sequence until their states part. With
``--random-std S`` it also prints the mean episode length of zero-mean Gaussian actions of std S (an untrained
policy's, the issue's 0.37) from the same starts; with ``--ppo-episodes N`` the mean episode length of a fresh
stable-baselines3 PPO (the shipped hyperparameters, agents/hyperparams/ppo.yml: log_std_init −1, std 0.37; its
stochastic actions through VecNormalize as in training) over N episodes from the first seed.
"""

from __future__ import annotations

import argparse
from collections import Counter

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines


def run(foot_contact: str, noise: float, seeds: range, steps: int, rule: str) -> tuple[float, Counter]:
    env = gym.make("biped_envs/CompassGaitStart-v0", foot_contact=foot_contact)
    successes, ends = 0, Counter()
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        policy = rule_baselines.make(rule, env)
        rng = np.random.default_rng(seed)
        state, start, info = None, np.array([True]), {}
        for _ in range(steps):
            action, state = policy.predict(obs, state=state, episode_start=start)
            start = np.array([False])
            action = np.clip(np.asarray(action, dtype=np.float64) + rng.normal(0.0, noise, 3), -1.0, 1.0)
            obs, _, terminated, truncated, info = env.step(action)
            if terminated or truncated:
                break
        successes += bool(info["is_success"])
        ends[info["fall_reason"] or ("success" if info["is_success"] else "no success")] += 1
    return successes / len(seeds), ends


def random_length(foot_contact: str, std: float, seeds: range) -> tuple[float, Counter]:
    """Mean episode length (control steps) of N(0, std²) actions, and the episode ends."""
    env = gym.make("biped_envs/CompassGaitStart-v0", foot_contact=foot_contact)
    lengths, ends = [], Counter()
    for seed in seeds:
        env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        steps, info = 0, {}
        while True:
            _, _, terminated, truncated, info = env.step(rng.normal(0.0, std, 3).clip(-1.0, 1.0))
            steps += 1
            if terminated or truncated:
                break
        lengths.append(steps)
        ends[info["fall_reason"] or "truncated"] += 1
    return float(np.mean(lengths)), ends


def ppo_initial_length(foot_contact: str, episodes: int, seed: int) -> tuple[float, Counter]:
    """Mean episode length (control steps) of an untrained PPO policy with the shipped hyperparameters."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from agents.config import hyperparams_for, split

    env_id = "biped_envs/CompassGaitStart-v0"
    run, algo_kwargs = split(hyperparams_for(env_id))
    venv = DummyVecEnv([lambda: gym.make(env_id, foot_contact=foot_contact)])
    venv.seed(seed)
    if run.get("normalize"):
        venv = VecNormalize(venv)
    model = PPO(run.get("policy", "MlpPolicy"), venv, seed=seed, device="cpu", **algo_kwargs)
    lengths, ends, steps = [], Counter(), 0
    obs = venv.reset()
    while len(lengths) < episodes:
        action, _ = model.predict(obs, deterministic=False)
        obs, _, done, infos = venv.step(action)
        steps += 1
        if done[0]:
            lengths.append(steps)
            ends[infos[0].get("fall_reason") or "truncated"] += 1
            steps = 0
    return float(np.mean(lengths)), ends


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--noise", type=float, default=0.05)
    parser.add_argument("--seeds", nargs=2, type=int, default=[1000, 1049], metavar=("FIRST", "LAST"))
    parser.add_argument("--steps", type=int, default=1000)
    parser.add_argument("--rule", default="thesis")
    parser.add_argument("--contacts", nargs="+", default=["rigid", "slide_and_roll"])
    parser.add_argument("--random-std", type=float, default=None)
    parser.add_argument("--ppo-episodes", type=int, default=0)
    args = parser.parse_args()
    if args.noise < 0.0:
        parser.error("--noise must be >= 0")
    seeds = range(args.seeds[0], args.seeds[1] + 1)
    for contact in args.contacts:
        rate, ends = run(contact, args.noise, seeds, args.steps, args.rule)
        print(f"{contact}: success {rate:.2f} over seeds {seeds.start}-{seeds.stop - 1} at noise std {args.noise}; "
              f"ends {dict(ends)}")
        if args.random_std is not None:
            length, ends = random_length(contact, args.random_std, seeds)
            print(f"{contact}: N(0, {args.random_std}²) actions: mean episode length {length:.1f} steps; "
                  f"ends {dict(ends)}")
        if args.ppo_episodes > 0:
            length, ends = ppo_initial_length(contact, args.ppo_episodes, seeds.start)
            print(f"{contact}: fresh PPO (agents/hyperparams/ppo.yml): mean episode length {length:.1f} steps over "
                  f"{args.ppo_episodes} episodes; ends {dict(ends)}")


if __name__ == "__main__":
    main()

"""Fingerprint of a rule's actions: a SHA-256 over every action it takes in a set of seeded episodes.

A refactor of a rule that must not change its behaviour leaves the fingerprint unchanged; run it on both
commits, each from its own checkout with ``PYTHONPATH=.`` (Python puts the script's folder, not the current one,
first on the path, so without it the installed copy of ``rule_baselines`` runs):

    PYTHONPATH=. python scripts/rule_action_hash.py          # thesis on the default envs and seeds
    python scripts/rule_action_hash.py --envs biped_envs/KneeWalkerStart-v0 --seeds 0 1 2 --steps 1000
    python scripts/rule_action_hash.py --params "{'kick_hip_limit': 1e3}"   # with the rule's keyword arguments

Besides the seeded episodes it starts the knee walker from rest at ``--rest-half-angles`` (where the thesis rule
steps its front foot out before pushing off).
"""

from __future__ import annotations

import argparse
import ast
import hashlib

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines

DEFAULT_ENVS = ["biped_envs/KneeWalkerStart-v0", "biped_envs/KneeWalkerRecover-v0", "biped_envs/TorsoWalkerStart-v0",
                "biped_envs/FootedWalkerRecover-v0", "biped_envs/CompassGaitRecover-v0"]


def hash_episode(digest, env, rule: str, seed: int, steps: int, params: dict) -> None:
    """Feed every action of one episode (at most ``steps`` control steps) into ``digest``."""
    obs, _ = env.reset(seed=seed)
    policy = rule_baselines.make(rule, env, **params)
    state, start = None, np.array([True])
    for _ in range(steps):
        action, state = policy.predict(obs, state=state, episode_start=start)
        start = np.array([False])
        digest.update(np.asarray(action, dtype=np.float64).tobytes())
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rule", default="thesis")
    parser.add_argument("--envs", nargs="+", default=DEFAULT_ENVS)
    parser.add_argument("--seeds", nargs="+", type=int, default=[100, 104, 135])
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--rest-half-angles", nargs="*", type=float, default=[0.14, 0.20])
    parser.add_argument("--params", default="{}", help="dict literal of the rule's keyword arguments")
    args = parser.parse_args()
    if args.steps < 1:
        parser.error("--steps must be at least 1")
    params = ast.literal_eval(args.params)
    if not isinstance(params, dict):
        parser.error(f"--params must be a dict literal, got {args.params!r}")
    digest = hashlib.sha256()
    for env_id in args.envs:
        for seed in args.seeds:
            hash_episode(digest, gym.make(env_id), args.rule, seed, args.steps, params)
    for alpha in args.rest_half_angles:
        env = gym.make("biped_envs/KneeWalkerStart-v0", init_state=np.array([-alpha, alpha, 0.0, 0.0]))
        hash_episode(digest, env, args.rule, 0, args.steps, params)
    print(digest.hexdigest())


if __name__ == "__main__":
    main()

"""Where a PPO run's time goes: cProfile over ``PPO.learn`` with the env's YAML hyperparameters (issue 14, item 5).

    PYTHONPATH=. python scripts/profile_ppo.py --env biped_envs/FootedWalkerWalk-v0 --updates 3

Prints the share of ``learn``'s wall time in SB3's rollout collection and in its updates, and inside the rollout the
env step (the walker env's own ``step`` and, within it, MuJoCo's ``mj_step``), the wrappers (Monitor, TimeLimit and
Gymnasium's checkers), VecNormalize and the policy's forward pass. Shares, not rates: on a shared machine only the
ratios measured in one run mean anything, and cProfile's per-call overhead inflates the Python-heavy pieces against
C ones such as ``mj_step``.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

import biped_envs  # noqa: F401
from agents.config import hyperparams_for, split

# (label, file suffix, function name; "~": a C function whose name contains it) of the profiled pieces; cumulative
# times, so nested pieces overlap.
PIECES = [
    ("learn (total)", "on_policy_algorithm.py", "learn"),
    ("rollout: collect_rollouts", "on_policy_algorithm.py", "collect_rollouts"),
    ("  policy forward (actions, values, log-probs)", "policies.py", "forward"),
    ("  DummyVecEnv.step_wait (all envs + wrappers)", "dummy_vec_env.py", "step_wait"),
    ("    Monitor.step", "monitor.py", "step"),
    ("    walker env step (MujocoWalkerEnv.step)", "envs/mujoco_walker.py", "step"),
    ("      the walker's physics step (mujoco/walker.py)", "mujoco/walker.py", "step"),
    ("        MuJoCo mj_step itself", "~", "mj_step"),
    ("      contacts, ZMP (_read_contacts)", "mujoco_walker.py", "_read_contacts"),
    ("      info dict (_info)", "mujoco_walker.py", "_info"),
    ("  VecNormalize.step_wait (normalise obs, rewards)", "vec_normalize.py", "step_wait"),
    ("update: PPO.train", "ppo.py", "train"),
]


def profile(env_id: str, updates: int) -> pstats.Stats:
    torch.set_num_threads(1)  # as agents.train
    run, algo_kwargs = split(hyperparams_for(env_id))
    n_envs = int(run["n_envs"])
    venv = VecNormalize(make_vec_env(env_id, n_envs=n_envs, seed=0, vec_env_cls=DummyVecEnv),
                        gamma=algo_kwargs["gamma"])
    model = PPO(run["policy"], venv, seed=0, **algo_kwargs)
    steps = updates * n_envs * algo_kwargs["n_steps"]
    profiler = cProfile.Profile()
    profiler.enable()
    model.learn(steps)
    profiler.disable()
    venv.close()
    return pstats.Stats(profiler)


def shares(stats: pstats.Stats) -> list[tuple[str, float, int]]:
    """(label, cumulative seconds, calls) for each piece."""
    rows = []
    for label, suffix, name in PIECES:
        seconds, calls = 0.0, 0
        for (filename, _, function), (_, ncalls, _, cumulative, _) in stats.stats.items():
            builtin = suffix == "~" and filename == "~" and name in function  # C functions: '<built-in ...>'
            if builtin or (function == name and filename.endswith(suffix) and suffix != "~"):
                seconds, calls = seconds + cumulative, calls + ncalls
        rows.append((label, seconds, calls))
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", default="biped_envs/FootedWalkerWalk-v0")
    parser.add_argument("--updates", type=int, default=2, help="PPO rollouts + updates to profile")
    parser.add_argument("--top", type=int, default=15, help="also print the top functions by own time")
    args = parser.parse_args()
    stats = profile(args.env, args.updates)
    rows = shares(stats)
    total = rows[0][1]
    print(f"{args.env}, {args.updates} PPO updates; share of learn()'s {total:.1f} s (cumulative, nested):")
    for label, seconds, calls in rows:
        print(f"  {label:55s} {100 * seconds / total:6.1f} %  ({calls} calls)")
    if args.top:
        stats.sort_stats("tottime").print_stats(args.top)


if __name__ == "__main__":
    main()

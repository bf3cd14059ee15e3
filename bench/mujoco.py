"""Throughput of the MuJoCo walkers: the single env against Gymnasium's Walker2d-v5, and PPO training through the
batched env against the ``DummyVecEnv`` path, each as a ratio measured in one run (issues 14 and 19).

    python -m bench.mujoco                  # prints the section; python -m bench writes it to docs/benchmarks.md
    python -m bench.mujoco --ppo-steps 8192 --repeats 3

Single env: ``gym.make(id)`` (its default wrappers) stepped under uniform random actions over the whole action
box, the same for every env, resetting at each episode end as training does. PPO: the shipped hyperparameters of
``FootedWalkerWalk-v1`` (agents/hyperparams/ppo.yml: 8 envs, n_steps 256, batch 256, 10 epochs, VecNormalize),
torch on one thread (as agents.train), on the training env ``agents.train.build_vec_env`` builds for ``vec="dummy"``
(``DummyVecEnv`` of Monitor-wrapped ``gym.make`` envs) and for ``vec="batched"`` (``MujocoWalkerVectorEnv`` through
``SB3VecEnvAdapter`` under ``VecMonitor``); ``learn`` of ``--ppo-steps`` env-steps each, the same seed. Also a null
env of the same spaces (free steps): the rate the learner itself allows, which bounds any env's.

Rates are per second of this process's CPU time (on a shared machine the wall clock also counts the waits for a
core); each rate is the best of ``--repeats`` interleaved runs (other work only ever slows a run down).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.vec_env import VecEnv

import biped_envs  # noqa: F401  (registers the envs)

REFERENCE = "Walker2d-v5"
MUJOCO_IDS = ["biped_envs/CompassWalkerWalk-v1", "biped_envs/FootedWalkerWalk-v1", "biped_envs/KneeWalkerWalk-v1",
              "biped_envs/TorsoWalkerWalk-v1"]
PPO_ID = "biped_envs/FootedWalkerWalk-v1"
PPO_PATHS = ("dummy", "batched", "null")


def single_env_rate(env_id: str, steps: int, seed: int = 0) -> float:
    """Steps per CPU second of ``gym.make(env_id).step`` under uniform random actions, resets included."""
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


class NullVecEnv(VecEnv):
    """A VecEnv of the spaces of ``env_id`` whose steps cost nothing: zero observations and rewards, never done."""

    def __init__(self, env_id: str, n_envs: int) -> None:
        env = gym.make(env_id)
        super().__init__(n_envs, env.observation_space, env.action_space)
        env.close()

    def reset(self) -> np.ndarray:
        return np.zeros((self.num_envs, *self.observation_space.shape))

    def step_async(self, actions: np.ndarray) -> None:
        pass

    def step_wait(self):
        return (np.zeros((self.num_envs, *self.observation_space.shape)), np.zeros(self.num_envs, np.float32),
                np.zeros(self.num_envs, dtype=bool), [{} for _ in range(self.num_envs)])

    def close(self) -> None:
        pass

    def get_attr(self, attr_name, indices=None):
        return [None] * self.num_envs

    def set_attr(self, attr_name, value, indices=None) -> None:
        pass

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


def ppo_rate(path: str, steps: int, seed: int = 0) -> float:
    """Env-steps per CPU second of ``PPO.learn`` on ``PPO_ID`` with its shipped hyperparameters, through ``path``
    (``"dummy"``, ``"batched"``: what agents.train builds; ``"null"``: free steps)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.config import hyperparams_for, split
    from agents.train import build_vec_env

    run, algo_kwargs = split(hyperparams_for(PPO_ID))
    n_envs = int(run["n_envs"])
    with tempfile.TemporaryDirectory() as monitor_dir:
        venv = NullVecEnv(PPO_ID, n_envs) if path == "null" else \
            build_vec_env(PPO_ID, n_envs, seed, {}, Path(monitor_dir), path)
        venv = VecNormalize(venv, gamma=algo_kwargs["gamma"])
        model = PPO(run["policy"], venv, seed=seed, device="cpu", **algo_kwargs)
        start = time.process_time()
        model.learn(steps)
        elapsed = time.process_time() - start
        venv.close()
    return model.num_timesteps / elapsed


def measure(env_steps: int, ppo_steps: int, repeats: int) -> tuple[dict[str, float], dict[str, float]]:
    """(single-env rates by ID, PPO rates by path), best of ``repeats`` interleaved runs each."""
    torch.set_num_threads(1)  # as agents.train
    single_env_rate(REFERENCE, 200)  # warm-up: imports, anything lazy
    ppo_rate("batched", 512)
    env_rates = {env_id: 0.0 for env_id in [REFERENCE, *MUJOCO_IDS]}
    ppo_rates = {path: 0.0 for path in PPO_PATHS}
    for repeat in range(repeats):  # interleaved, so that a busy spell slows every run alike
        for env_id in env_rates:
            env_rates[env_id] = max(env_rates[env_id], single_env_rate(env_id, env_steps))
        for path in PPO_PATHS:
            ppo_rates[path] = max(ppo_rates[path], ppo_rate(path, ppo_steps))
        print(f"  MuJoCo pass {repeat + 1}/{repeats} done", flush=True)
    return env_rates, ppo_rates


def section(env_rates: dict[str, float], ppo_rates: dict[str, float], command: str, env_steps: int,
            ppo_steps: int) -> str:
    """The report's MuJoCo section (markdown)."""
    reference = env_rates[REFERENCE]
    lines = [
        "## MuJoCo walkers",
        "",
        f"By `{command}` (`bench/mujoco.py`; {env_steps:,} steps per env, {ppo_steps:,} PPO env-steps per path, best "
        "of interleaved repeats), env-steps per CPU second of the process. Single env: `gym.make` under uniform "
        f"random actions over the whole action box, resets included, against {REFERENCE} the same way.",
        "",
        f"| env | steps/s (CPU) | ÷ {REFERENCE} |",
        "| --- | ---: | ---: |",
    ]
    lines += [f"| `{env_id}` | {rate:,.0f} | {rate / reference:.2f}× |" for env_id, rate in env_rates.items()]
    dummy = ppo_rates["dummy"]
    labels = {"dummy": "`vec=\"dummy\"`: `DummyVecEnv` of Monitor-wrapped `gym.make` envs (the old path)",
              "batched": "`vec=\"batched\"`: `MujocoWalkerVectorEnv` through `SB3VecEnvAdapter` + `VecMonitor`",
              "null": "a null env of the same spaces (free steps: the learner's own bound)"}
    lines += [
        "",
        f"PPO training on `{PPO_ID}` with its shipped hyperparameters (agents/hyperparams/ppo.yml: 8 envs, n_steps "
        "256, batch 256, 10 epochs, VecNormalize; torch on one thread), the training env `agents.train` builds:",
        "",
        "| path | env-steps/s (CPU) | ÷ old path |",
        "| --- | ---: | ---: |",
    ]
    lines += [f"| {labels[path]} | {rate:,.0f} | {rate / dummy:.2f}× |" for path, rate in ppo_rates.items()]
    learner, env_old = 1.0 / ppo_rates["null"], 1.0 / dummy - 1.0 / ppo_rates["null"]
    env_new = 1.0 / ppo_rates["batched"] - 1.0 / ppo_rates["null"]
    lines += [
        "",
        f"Per env-step, the learner itself (policy forward passes, rollout buffer, VecNormalize, the 10 epochs of "
        f"updates) takes {learner * 1e6:.0f} µs and the envs {env_old * 1e6:.0f} µs on the old path, "
        f"{env_new * 1e6:.0f} µs batched: no env, however fast, can train more than "
        f"{ppo_rates['null'] / dummy:.2f}× faster than the old path with these hyperparameters on one torch thread.",
    ]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-steps", type=int, default=3000)
    parser.add_argument("--ppo-steps", type=int, default=8192)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    env_rates, ppo_rates = measure(args.env_steps, args.ppo_steps, args.repeats)
    command = (f"python -m bench.mujoco --env-steps {args.env_steps} --ppo-steps {args.ppo_steps} "
               f"--repeats {args.repeats}")
    print(section(env_rates, ppo_rates, command, args.env_steps, args.ppo_steps))


if __name__ == "__main__":
    main()

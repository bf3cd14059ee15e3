"""The rules-vs-PPO experiment: train PPO on each task with several seeds, evaluate against the rules, report.

    python -m agents.experiment --timesteps 5e5 --seeds 0 1 2                  # train + evaluate + docs/results.md
    python -m agents.experiment --evaluate-only                                # re-evaluate the committed agents

Trained policies are kept as the RL Zoo's trained-agents collection does: ``trained_agents/ppo/<env>_seed<k>/``
holds ``model.zip``, ``vecnormalize.pkl``, ``config.yml`` and the training logs the report reads
(``eval/evaluations.npz``, ``wallclock.csv``), so ``python -m agents.evaluate`` reproduces every number without
retraining. Training runs themselves go to ``runs/`` (not committed).
"""

from __future__ import annotations

import argparse
import json
import shutil
import time
from pathlib import Path

import gymnasium as gym

import biped_envs  # noqa: F401
from agents.evaluate import evaluate
from agents.train import train

TASKS = {
    "biped_envs/CompassGaitWalk-v0": ["rule:thesis", "rule:virtual_gravity"],
    "biped_envs/CompassGaitStart-v0": ["rule:thesis", "rule:ankle_push_off"],
    "biped_envs/CompassGaitRecover-v0": ["rule:thesis", "rule:virtual_gravity"],
    "biped_envs/FootedWalkerWalk-v0": ["rule:thesis", "rule:virtual_gravity"],
    "biped_envs/FootedWalkerStart-v0": ["rule:thesis", "rule:ankle_push_off"],
    "biped_envs/FootedWalkerRecover-v0": ["rule:thesis", "rule:virtual_gravity"],
}
PUSH_FORCES = [0.0, 20.0, 40.0, 60.0, 80.0, 100.0]
AGENTS_DIR = Path("trained_agents/ppo")
KEPT_FILES = ("model.zip", "vecnormalize.pkl", "config.yml", "wallclock.csv", "eval/evaluations.npz")


def agent_dir(env_id: str, seed: int) -> Path:
    return AGENTS_DIR / f"{env_id.split('/')[-1]}_seed{seed}"


def keep_agent(run: Path, target: Path) -> None:
    for name in KEPT_FILES:
        (target / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(run / name, target / name)


def run_experiment(timesteps: float, seeds: list[int], episodes: int, evaluate_only: bool, out: Path,
                   tasks: list[str]) -> None:
    timings: dict[str, dict] = {}
    timing_file = out / "timings.json"
    if timing_file.exists():
        timings = json.loads(timing_file.read_text())
    for env_id in tasks:
        if env_id not in gym.registry:
            print(f"skip {env_id}: not registered")
            continue
        if not evaluate_only:
            for seed in seeds:
                started = time.time()
                run = train(env_id, timesteps=timesteps, seed=seed,
                            out=Path("runs") / f"{env_id.split('/')[-1]}_ppo_seed{seed}")
                keep_agent(run, agent_dir(env_id, seed))
                timings.setdefault(env_id, {})[f"train_seed{seed}"] = time.time() - started
                print(f"{env_id} seed {seed}: trained in {time.time() - started:.0f} s", flush=True)
        agents = ",".join(str(agent_dir(env_id, seed)) for seed in seeds if agent_dir(env_id, seed).exists())
        policies = TASKS[env_id] + ([f"ppo:{agents}"] if agents else [])
        started = time.time()
        evaluate(env_id, policies, episodes=episodes, out=out / env_id.split("/")[-1].removesuffix("-v0"),
                 push_forces=PUSH_FORCES if "Recover" in env_id else None)
        timings.setdefault(env_id, {})["evaluate"] = time.time() - started
        print(f"{env_id}: evaluated in {time.time() - started:.0f} s", flush=True)
        out.mkdir(parents=True, exist_ok=True)
        timing_file.write_text(json.dumps(timings, indent=1))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timesteps", type=float, default=5e5, help="PPO budget per run")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes per policy and seed")
    parser.add_argument("--evaluate-only", action="store_true", help="use the agents in trained_agents/")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS))
    parser.add_argument("--out", type=Path, default=Path("docs/results"))
    args = parser.parse_args()
    unknown = [t for t in args.tasks if t not in TASKS]
    if unknown:
        parser.error(f"unknown tasks {unknown}; choose from {list(TASKS)}")
    run_experiment(args.timesteps, args.seeds, args.episodes, args.evaluate_only, args.out, args.tasks)


if __name__ == "__main__":
    main()

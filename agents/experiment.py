"""The rules-vs-PPO experiment: train PPO on each task with several seeds, evaluate against the rules, report.

    python -m agents.experiment --timesteps 5e5 --seeds 0 1 2                  # train + evaluate + docs/results.md
    python -m agents.experiment --evaluate-only                                # re-evaluate the committed agents

Trained policies are kept as the RL Zoo's trained-agents collection does: ``trained_agents/ppo/<env>_seed<k>/``
holds ``model.zip``, ``vecnormalize.npz``, ``config.yml`` and the training logs the report reads
(``eval/evaluations.npz``, ``wallclock.csv``), so ``python -m agents.evaluate`` reproduces every number without
retraining. Training runs themselves go to ``runs/`` (not committed).
"""

from __future__ import annotations

import argparse
import csv
import json
import shutil
import sys
import time
from pathlib import Path

import gymnasium as gym
import yaml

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
KEPT_FILES = ("model.zip", "vecnormalize.npz", "config.yml", "wallclock.csv", "eval/evaluations.npz")


def agent_dir(env_id: str, seed: int) -> Path:
    return AGENTS_DIR / f"{env_id.split('/')[-1]}_seed{seed}"


def keep_agent(run: Path, target: Path) -> None:
    for name in KEPT_FILES:
        (target / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(run / name, target / name)


def trained(folder: Path, timesteps: float) -> bool:
    """A kept agent trained for ``timesteps`` (so an interrupted experiment can be rerun without retraining)."""
    config = folder / "config.yml"
    return (folder / "model.zip").exists() and config.exists() and \
        yaml.safe_load(config.read_text())["timesteps"] == int(timesteps)


def training_seconds(folder: Path) -> float:
    """Training wall time of a kept agent: the last row of its wallclock.csv (NaN if the agent is gone, e.g. deleted
    to be retrained)."""
    if not (folder / "wallclock.csv").exists():
        return float("nan")
    rows = (folder / "wallclock.csv").read_text().strip().splitlines()
    return float(rows[-1].split(",")[1]) if len(rows) > 1 else float("nan")


def run_experiment(timesteps: float, seeds: list[int], episodes: int, evaluate_only: bool, out: Path,
                   tasks: list[str]) -> None:
    timings: dict[str, dict] = {}
    timing_file = out / "timings.json"
    if timing_file.exists():
        timings = json.loads(timing_file.read_text())
    # The commands that made the results, in order; running one again supersedes its earlier run.
    command = "python -m agents.experiment " + " ".join(sys.argv[1:])
    timings["commands"] = [c for c in timings.get("commands", []) if c != command] + [command]
    for env_id in tasks:
        if env_id not in gym.registry:
            print(f"skip {env_id}: not registered")
            continue
        if not evaluate_only:
            for seed in seeds:
                if trained(agent_dir(env_id, seed), timesteps):
                    print(f"{env_id} seed {seed}: kept agent already trained for {timesteps:.0f} steps", flush=True)
                    continue
                run = train(env_id, timesteps=timesteps, seed=seed,
                            out=Path("runs") / f"{env_id.split('/')[-1]}_ppo_seed{seed}", overwrite=True)
                keep_agent(run, agent_dir(env_id, seed))
                print(f"{env_id} seed {seed}: trained in {training_seconds(agent_dir(env_id, seed)):.0f} s",
                      flush=True)
        kept = [seed for seed in seeds if agent_dir(env_id, seed).exists()]
        agents = ",".join(str(agent_dir(env_id, seed)) for seed in kept)
        policies = TASKS[env_id] + ([f"ppo:{agents}"] if agents else [])
        started = time.time()
        evaluate(env_id, policies, episodes=episodes, out=out / env_id.split("/")[-1].removesuffix("-v0"),
                 push_forces=PUSH_FORCES if "Recover" in env_id else None)
        timings.setdefault(env_id, {})["evaluate"] = time.time() - started
        print(f"{env_id}: evaluated in {time.time() - started:.0f} s", flush=True)
        out.mkdir(parents=True, exist_ok=True)
        timing_file.write_text(json.dumps(timings, indent=1))


def _read_csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path) as handle:
        return list(csv.DictReader(handle))


def write_summary(out: Path, command: str) -> Path:
    """docs/results/README.md: one row per task from the per-task reports, with the training wall times."""
    timings = json.loads((out / "timings.json").read_text()) if (out / "timings.json").exists() else {}
    commands = timings.get("commands", [command])
    lines = ["# Rules against PPO", "", "Generated by " + ", then ".join(f"`{c}`" for c in commands) +
             "; per-task reports, plots, CSVs and videos in the folders beside this file. Success: mean with a "
             "95 % bootstrap CI; for PPO also the IQM over training seeds.", "",
             "| task | policy | success | PPO IQM (seeds) | speed (m/s) | COT | falls |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    reach_lines = []
    for env_id in TASKS:
        if env_id not in timings:
            continue
        folder = out / env_id.split("/")[-1].removesuffix("-v0")
        for row in _read_csv(folder / "summary.csv"):
            success = f"{float(row['success']):.2f} [{float(row['success_low']):.2f}, {float(row['success_high']):.2f}]"
            iqm = "–" if row["iqm"] in ("", "nan") else \
                f"{float(row['iqm']):.2f} [{float(row['iqm_low']):.2f}, {float(row['iqm_high']):.2f}]"
            cot = "–" if row["cot"] in ("", "nan") else f"{float(row['cot']):.3f}"
            lines.append(f"| [{folder.name}]({folder.name}/report.md) | {row['policy']} | {success} | {iqm} | "
                         f"{float(row['mean_speed']):.2f} | {cot} | {row['falls']} |")
        for row in _read_csv(folder / "time_to_rule_success.csv"):
            steps = ("– (no rule succeeds)" if not float(row["target"]) > 0 else
                     "not reached" if row["timesteps"] in ("", "nan") else f"{float(row['timesteps']):.0f}")
            wall = "–" if row["seconds"] in ("", "nan") else f"{float(row['seconds']):.0f}"
            total = training_seconds(Path(row["run_path"]))
            reach_lines.append(f"| {folder.name} | {Path(row['run_path']).name} | {float(row['target']):.2f} | {steps} | {wall} | "
                               f"{float(row['budget_timesteps']):.0f} | {total:.0f} |")
    if reach_lines:
        lines += ["", "## How long PPO takes to reach the best rule's success rate", "",
                  "Timesteps and training wall time (this machine, 2 cores shared with the evaluation) at the first "
                  "periodic evaluation (10 episodes) whose success rate reached the best rule's; the budget is the "
                  "run's length.", "",
                  "| task | agent | rule success | timesteps | wall (s) | budget (timesteps) | run wall time (s) |",
                  "| --- | --- | --- | --- | --- | --- | --- |"] + reach_lines
    path = out / "README.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timesteps", type=float, default=5e5, help="PPO budget per run")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes per policy and seed")
    parser.add_argument("--evaluate-only", action="store_true", help="use the agents in trained_agents/")
    parser.add_argument("--tasks", nargs="+", default=list(TASKS))
    parser.add_argument("--out", type=Path, default=Path("docs/results"))
    parser.add_argument("--summarise-only", action="store_true", help="only rewrite docs/results/README.md")
    args = parser.parse_args()
    command = "python -m agents.experiment " + " ".join(sys.argv[1:])
    if args.summarise_only:
        print(f"wrote {write_summary(args.out, command)}")
        return
    unknown = [t for t in args.tasks if t not in TASKS]
    if unknown:
        parser.error(f"unknown tasks {unknown}; choose from {list(TASKS)}")
    run_experiment(args.timesteps, args.seeds, args.episodes, args.evaluate_only, args.out, args.tasks)
    print(f"wrote {write_summary(args.out, command)}")


if __name__ == "__main__":
    main()

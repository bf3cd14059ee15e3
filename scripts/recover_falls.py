"""Where a rule falls on a Recover task: each fall with what happened shortly before it.

Runs seeded episodes of a rule and counts its falls by reason and context: within ``--push-window`` s after a push
on the hip, within ``--stop-window`` s after a full stop (the task's stop at a heel strike), within five control
steps of a heel strike, or none of these ("walking"). The closing notes quote it for the thesis rule on the MuJoCo
footed walker.

    python scripts/recover_falls.py [--env biped_envs/FootedWalkerRecover-v0] [--rule thesis] [--episodes 50]

Pushes are read off the MuJoCo walker (the force it applies to the hip), so the env must be a MuJoCo one.
"""

from __future__ import annotations

import argparse
from collections import Counter

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines
from biped_envs.evaluation import run_episode

HEEL_STRIKE_WINDOW_STEPS = 5


def fall_contexts(env_id: str, rule: str, episodes: int, push_window: float, stop_window: float) -> Counter:
    env = gym.make(env_id)
    policy = rule_baselines.make(rule, env)
    dt = env.unwrapped.dt
    outcomes: Counter = Counter()
    for seed in range(episodes):
        # Control-step index of the latest step, push, full stop and heel strike.
        last = {"step": -1, "push": -np.inf, "stop": -np.inf, "heel strike": -np.inf}

        def note(obs, info) -> None:
            last["step"] += 1
            walker = env.unwrapped.walker
            if walker.data.xfrc_applied[walker._hip_body, 0] != 0.0:
                last["push"] = last["step"]
            if info["heel_strike"]:
                last["heel strike"] = last["step"]
                if info["phase"] == "double" and obs[2] == 0.0 and obs[3] == 0.0:  # the task stopped it there
                    last["stop"] = last["step"]

        record = run_episode(env, policy, seed, on_step=note)
        if not record.fall_reason:
            outcomes["success" if record.success else "no fall, no success"] += 1
            continue
        step = last["step"]
        context = [name for name, recent in (
            ("push", (step - last["push"]) * dt <= push_window),
            ("stop", (step - last["stop"]) * dt <= stop_window),
            ("heel strike", step - last["heel strike"] <= HEEL_STRIKE_WINDOW_STEPS)) if recent]
        outcomes[f"{record.fall_reason} after {' + '.join(context) if context else 'walking'}"] += 1
    return outcomes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="biped_envs/FootedWalkerRecover-v0")
    parser.add_argument("--rule", default="thesis")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--push-window", type=float, default=1.0, help="s after a push")
    parser.add_argument("--stop-window", type=float, default=2.0, help="s after a full stop")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    outcomes = fall_contexts(args.env, args.rule, args.episodes, args.push_window, args.stop_window)
    print(f"{args.rule} on {args.env}, seeds 0…{args.episodes - 1}:")
    for outcome, count in outcomes.most_common():
        print(f"  {count:3d}  {outcome}")


if __name__ == "__main__":
    main()

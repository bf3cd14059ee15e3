"""Success rate of a rule on a few envs for each of several parameter settings, on a chosen range of seeds.

How the ``thesis`` rule's soft-impact settings were chosen on seeds that the report does not use (its docstring):

    python scripts/sweep_rule.py --first-seed 100 --settings "{'impact_settle_time': 0.02}" \\
        "{'impact_settle_time': 0.03}" "{'impact_settle_time': 0.04}"

Each setting is a Python dict literal of the rule's keyword arguments (``{}``: its defaults).
"""

from __future__ import annotations

import argparse
import ast

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines
from biped_envs.evaluation import run_episodes

FOOTED_TASKS = ["biped_envs/FootedWalkerWalk-v0", "biped_envs/FootedWalkerStart-v0",
                "biped_envs/FootedWalkerRecover-v0"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rule", default="thesis")
    parser.add_argument("--envs", nargs="+", default=FOOTED_TASKS)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--settings", nargs="+", default=["{}"], help="dict literals of the rule's parameters")
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    settings = []
    for text in args.settings:
        setting = ast.literal_eval(text)
        if not isinstance(setting, dict):
            parser.error(f"--settings entries must be dict literals, got {text!r}")
        settings.append(setting)
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    print(f"{args.rule}, seeds {seeds.start}…{seeds.stop - 1}: success rate")
    for setting in settings:
        rates = []
        for env_id in args.envs:
            records = run_episodes(env_id, lambda env: rule_baselines.make(args.rule, env, **setting), seeds)
            rates.append(f"{env_id.split('/')[-1]} {sum(r.success for r in records) / len(records):.2f}")
        print(f"  {setting}: " + ", ".join(rates), flush=True)


if __name__ == "__main__":
    main()

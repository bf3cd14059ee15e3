"""Success rate of a rule on a few envs for each of several parameter settings, on a chosen range of seeds.

How the ``thesis`` rule's soft-impact settings were chosen on seeds that the report does not use (its docstring):

    python scripts/sweep_rule.py --first-seed 100 --settings "{'impact_settle_time': 0.02}" \\
        "{'impact_settle_time': 0.03}" "{'impact_settle_time': 0.04}"

Each setting is a Python dict literal of the rule's keyword arguments (``{}``: its defaults). Instead of listing
settings, ``--ranges "{'hip_stiffness': (100, 250), ...}" --samples 16`` draws that many settings uniformly from the
ranges (a random search; ``--search-seed`` fixes the draws) after the defaults. Keep ``--first-seed`` away from the
report's seeds 0–49, so that what is chosen is not tuned to the report.
"""

from __future__ import annotations

import argparse
import ast

import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines
from biped_envs.evaluation import run_episodes

FOOTED_TASKS = ["biped_envs/FootedWalkerWalk-v0", "biped_envs/FootedWalkerStart-v0",
                "biped_envs/FootedWalkerRecover-v0"]


def drawn_settings(ranges_text: str, samples: int, search_seed: int, parser) -> list[dict]:
    """The defaults, then ``samples`` settings drawn uniformly from the ranges."""
    ranges = ast.literal_eval(ranges_text)
    if not isinstance(ranges, dict) or not all(isinstance(r, tuple) and len(r) == 2 for r in ranges.values()):
        parser.error(f"--ranges must be a dict literal of (low, high) pairs, got {ranges_text!r}")
    rng = np.random.default_rng(search_seed)
    return [{}] + [{name: round(float(rng.uniform(low, high)), 3) for name, (low, high) in ranges.items()}
                   for _ in range(samples)]


def listed_settings(texts: list[str], parser) -> list[dict]:
    settings = []
    for text in texts:
        setting = ast.literal_eval(text)
        if not isinstance(setting, dict):
            parser.error(f"--settings entries must be dict literals, got {text!r}")
        settings.append(setting)
    return settings


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rule", default="thesis")
    parser.add_argument("--envs", nargs="+", default=FOOTED_TASKS)
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--settings", nargs="+", default=["{}"], help="dict literals of the rule's parameters")
    parser.add_argument("--ranges", help="dict literal: parameter -> (low, high), for a random search")
    parser.add_argument("--samples", type=int, default=16, help="settings drawn from --ranges")
    parser.add_argument("--search-seed", type=int, default=0)
    args = parser.parse_args()
    if args.episodes < 1 or args.samples < 1:
        parser.error("--episodes and --samples must be at least 1")
    settings = (drawn_settings(args.ranges, args.samples, args.search_seed, parser) if args.ranges
                else listed_settings(args.settings, parser))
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

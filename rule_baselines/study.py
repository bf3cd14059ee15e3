"""Studies of a rule over seeded episodes: the measurements behind docs/rules/thesis_extensions.md.

    python -m rule_baselines.study success --envs biped_envs/FootedWalkerRecover-v0 --first-seed 100 \\
        --settings "{}" "{'extensions': {'vault_push': False}}"
    python -m rule_baselines.study falls --env biped_envs/FootedWalkerRecover-v0 --first-seed 100
    python -m rule_baselines.study friction --first-seed 100 --episodes 30

``success``: the success rate on each env for each setting (a Python dict literal of the rule's keyword arguments,
``{}`` its defaults), or for ``--samples`` settings drawn uniformly from ``--ranges`` after the defaults (a random
search). ``falls``: each fall of a MuJoCo walker by reason and by what happened shortly before it — a push on the
hip (within ``--push-window`` s), the task's full stop (``--stop-window`` s), a heel strike (five control steps) —
or "walking". ``friction``: the ratio |F_x| / μ F_y of every loaded MuJoCo foot (> 10 N) moving along the ground
faster than ``SLIP_SPEED``, as percentiles: a foot that really slides sits on its cone (ratio 1), a landing foot
that the soft contact brings to rest far inside it; the evidence for
``biped_envs.envs.mujoco_walker.SLIP_FRICTION_FRACTION``. Choose settings on seeds the report does not use
(``--first-seed 100``; the report's are 0–49).
"""

from __future__ import annotations

import argparse
import ast
from collections import Counter

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines
from biped_envs.envs.mujoco_walker import SLIP_SPEED
from biped_envs.evaluation import run_episode, run_episodes

FOOTED_TASKS = ["biped_envs/FootedWalkerWalk-v0", "biped_envs/FootedWalkerStart-v0",
                "biped_envs/FootedWalkerRecover-v0"]
HEEL_STRIKE_WINDOW_STEPS = 5
FRICTION_CASES = (("passive", "biped_envs/FootedWalkerWalk-v0"), ("thesis", "biped_envs/FootedWalkerRecover-v0"))


def success_rates(rule: str, env_ids: list[str], setting: dict, seeds: range) -> list[float]:
    """The success rate of ``rule`` with the keyword arguments ``setting`` on each env, over ``seeds``."""
    rates = []
    for env_id in env_ids:
        records = run_episodes(env_id, lambda env: rule_baselines.make(rule, env, **setting), seeds)
        rates.append(sum(r.success for r in records) / len(records))
    return rates


def fall_contexts(env_id: str, rule: str, setting: dict, seeds: range, push_window: float,
                  stop_window: float) -> Counter:
    """Outcomes of ``rule`` on a MuJoCo walker env: successes, and each fall as "<reason> after <context>"."""
    env = gym.make(env_id)
    if not hasattr(env.unwrapped, "walker"):
        raise ValueError(f"falls reads the pushes off a MuJoCo walker; {env_id} is not one")
    policy = rule_baselines.make(rule, env, **setting)
    dt = env.unwrapped.dt
    outcomes: Counter = Counter()
    for seed in seeds:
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


def friction_ratios(rule: str, env_id: str, seeds: range) -> np.ndarray:
    """|F_x| / μ F_y of every loaded foot of a MuJoCo walker moving faster than ``SLIP_SPEED``, at every step."""
    env = gym.make(env_id)
    policy = rule_baselines.make(rule, env)
    mu = env.unwrapped.params.friction
    ratios = []

    def note_fast_feet(*_) -> None:
        ratios.extend(abs(c.tangential_force) / (mu * c.normal_force) for c in env.unwrapped._contacts
                      if c.in_contact and c.normal_force > 10.0 and c.slip_speed > SLIP_SPEED)

    for seed in seeds:
        run_episode(env, policy, seed, on_step=note_fast_feet)
    return np.array(ratios)


def parse_setting(text: str, parser: argparse.ArgumentParser) -> dict:
    try:
        setting = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        setting = None
    if not isinstance(setting, dict):
        parser.error(f"a setting must be a dict literal of the rule's keyword arguments, got {text!r}")
    return setting


def drawn_settings(ranges_text: str, samples: int, search_seed: int, parser: argparse.ArgumentParser) -> list[dict]:
    """The defaults, then ``samples`` settings drawn uniformly from the ranges."""
    ranges = parse_setting(ranges_text, parser)
    if not all(isinstance(r, tuple) and len(r) == 2 for r in ranges.values()):
        parser.error(f"--ranges must be a dict literal of (low, high) pairs, got {ranges_text!r}")
    rng = np.random.default_rng(search_seed)
    return [{}] + [{name: round(float(rng.uniform(low, high)), 3) for name, (low, high) in ranges.items()}
                   for _ in range(samples)]


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    commands = parser.add_subparsers(dest="command", required=True)
    seeded = argparse.ArgumentParser(add_help=False)
    seeded.add_argument("--episodes", type=int, default=50)
    seeded.add_argument("--first-seed", type=int, default=100)
    common = argparse.ArgumentParser(add_help=False, parents=[seeded])
    common.add_argument("--rule", default="thesis")
    success = commands.add_parser("success", parents=[common], help="success rate per setting")
    success.add_argument("--envs", nargs="+", default=FOOTED_TASKS)
    success.add_argument("--settings", nargs="+", default=["{}"], help="dict literals of the rule's parameters")
    success.add_argument("--ranges", help="dict literal: parameter -> (low, high), for a random search")
    success.add_argument("--samples", type=int, default=16, help="settings drawn from --ranges")
    success.add_argument("--search-seed", type=int, default=0)
    falls = commands.add_parser("falls", parents=[common], help="falls by reason and context")
    falls.add_argument("--env", default="biped_envs/FootedWalkerRecover-v0")
    falls.add_argument("--settings", nargs="+", default=["{}"], help="dict literals of the rule's parameters")
    falls.add_argument("--push-window", type=float, default=1.0, help="s after a push")
    falls.add_argument("--stop-window", type=float, default=2.0, help="s after a full stop")
    commands.add_parser("friction", parents=[seeded], help="friction ratios of fast-moving loaded feet (passive "
                        "on FootedWalkerWalk, thesis on FootedWalkerRecover)")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be at least 1, got {args.episodes}")
    seeds = range(args.first_seed, args.first_seed + args.episodes)
    span = f"seeds {seeds.start}…{seeds.stop - 1}"
    if args.command == "success":
        if args.samples < 1:
            parser.error(f"--samples must be at least 1, got {args.samples}")
        settings = (drawn_settings(args.ranges, args.samples, args.search_seed, parser) if args.ranges
                    else [parse_setting(text, parser) for text in args.settings])
        print(f"{args.rule}, {span}: success rate")
        for setting in settings:
            rates = success_rates(args.rule, args.envs, setting, seeds)
            print(f"  {setting}: " + ", ".join(f"{e.split('/')[-1]} {r:.2f}" for e, r in zip(args.envs, rates)),
                  flush=True)
    elif args.command == "falls":
        for setting in [parse_setting(text, parser) for text in args.settings]:
            outcomes = fall_contexts(args.env, args.rule, setting, seeds, args.push_window, args.stop_window)
            print(f"{args.rule} {setting} on {args.env}, {span}:")
            for outcome, count in outcomes.most_common():
                print(f"  {count:3d}  {outcome}", flush=True)
    else:
        print(f"|F_x| / mu F_y of loaded feet faster than {SLIP_SPEED} m/s, {span}:")
        print("  rule / env: steps; 5 25 50 75 95th percentiles")
        for rule, env_id in FRICTION_CASES:
            ratios = friction_ratios(rule, env_id, seeds)
            cells = " ".join(f"{q:.3f}" for q in np.percentile(ratios, [5, 25, 50, 75, 95])) if ratios.size else "–"
            print(f"  {rule} / {env_id.split('/')[-1]}: {ratios.size}; {cells}", flush=True)


if __name__ == "__main__":
    main()

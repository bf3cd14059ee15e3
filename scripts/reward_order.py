"""Do the rewards order episodes as success does? Returns of standing, falling and succeeding, per ID and version.

Three recorded episodes per env ID and seed (``tests/test_reward_order.py`` checks the same order on them):

- **standing**: from rest on both feet (half-angle ``REST_HALF_ANGLE``; ``Start`` from its own standing reset), the
  ``passive`` rule: zero hip and ankle torques (on the knee and torso walkers the rules' knee gait holds the knees
  straight and the torso upright);
- **falling**: the ``thesis`` rule for its first ``FALL_AFTER_STEPS`` heel strikes, then the swing leg held back at
  the full hip torque (``SwingLegHeldBack``): the walker cannot step and falls;
- **succeeding**: the ``thesis`` rule, counted where the episode meets the task's success.

The order the tasks ask for: every success earns more than every fall, and every fall at least what standing earns.
``-v0`` pays standing its alive bonus (200 on a 10 s level-ground episode), more than the falls; ``-v1`` pays
progress only (biped_envs.tasks). Writes docs/rewards.md:

    python scripts/reward_order.py [--seeds 0 1 2 3 4] [--start-seeds 50] [--out docs/rewards.md]
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
import rule_baselines
from biped_envs.envs.mujoco_ids import MUJOCO_ENVS, VERSION_KWARGS, versioned_id
from biped_envs.evaluation import episode_actor
from biped_envs.registration import ANALYTIC_TASKS
from rule_baselines.base import RulePolicy

#: Every ID at version 0, the analytic ones first.
BASE_IDS = [f"biped_envs/CompassGait{task}-v0" for task in ANALYTIC_TASKS] + list(MUJOCO_ENVS)
REST_HALF_ANGLE = 0.25  # rad, each leg from the normal: inside StartTask's stance range
FALL_AFTER_STEPS = 3
KINDS = ("standing", "falling", "success")


class SwingLegHeldBack(RulePolicy):
    """The swing leg pulled back at the full hip torque, the ankles free: the walker cannot put a foot forward."""

    name = "swing_leg_held_back"

    def torques(self, obs: np.ndarray) -> np.ndarray:
        return np.array([-self.torque_limits[0], 0.0, 0.0])


@dataclass
class Episode:
    """What one recorded episode earned and did."""

    kind: str
    seed: int
    ret: float  # the return: the sum of the rewards
    terms: dict[str, float]  # the sum of each reward term
    control_steps: int
    steps_taken: int
    distance: float
    fallen: bool
    success: bool


def run(env: gym.Env, kind: str, seed: int) -> Episode:
    """One episode of ``kind`` (module docstring) on ``env`` from ``env.reset(seed=seed)``."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    options = None
    if kind == "standing" and env.unwrapped.task.name != "Start":
        options = {"init_state": (-REST_HALF_ANGLE, REST_HALF_ANGLE, 0.0, 0.0)}
    obs, info = env.reset(seed=seed, options=options)
    act = episode_actor(rule_baselines.make("passive" if kind == "standing" else "thesis", env))
    held_back = episode_actor(SwingLegHeldBack(env))
    ret, terms, control_steps = 0.0, {}, 0
    while True:
        falling = kind == "falling" and info["steps_taken"] >= FALL_AFTER_STEPS
        obs, reward, terminated, truncated, info = env.step(held_back(obs) if falling else act(obs))
        ret += reward
        control_steps += 1
        for name in (key for key in info if key.startswith("reward_")):
            terms[name.removeprefix("reward_")] = terms.get(name.removeprefix("reward_"), 0.0) + info[name]
        if terminated or truncated:
            break
    return Episode(kind, seed, ret, terms, control_steps, int(info["steps_taken"]), float(info["distance"]),
                   bool(info["fallen"]), bool(info["is_success"]))


def counted(episodes: list[Episode], kind: str) -> list[Episode]:
    """The episodes of ``kind`` that are what the kind means: every standing one, the falling ones that fell, the
    successes that succeeded."""
    return [e for e in episodes if e.kind == kind
            and (kind == "standing" or (kind == "falling" and e.fallen) or (kind == "success" and e.success))]


def order_holds(episodes: list[Episode]) -> bool:
    """Every success above every fall, every fall at least every standing episode (of those ``counted``)."""
    returns = {kind: [e.ret for e in counted(episodes, kind)] for kind in KINDS}
    return (min(returns["success"], default=math.inf) > max(returns["falling"], default=-math.inf)
            and min(returns["falling"], default=math.inf) >= max(returns["standing"], default=-math.inf))


def _number(value: float) -> str:
    text = f"{value:.1f}"
    return "0.0" if text == "-0.0" else text


def _spread(values: list[float]) -> str:
    if not values:
        return "–"
    if len(values) == 1:
        return _number(values[0])
    return f"{_number(float(np.mean(values)))} [{_number(min(values))}, {_number(max(values))}]"


def order_table(seeds: list[int]) -> tuple[list[str], dict[int, int], float]:
    """The table of returns per ID and version, the IDs where the order holds per version, and the seconds it
    took."""
    started = time.perf_counter()
    holds = dict.fromkeys(VERSION_KWARGS, 0)
    versions = sorted(VERSION_KWARGS)
    head = "| ID | " + " | ".join(f"{kind} v{v}" for v in versions for kind in KINDS) + " | " + " | ".join(
        f"order v{v}" for v in versions) + " |"
    lines = [head, "|" + " --- |" * (1 + 4 * len(versions))]
    for base_id in BASE_IDS:
        cells, orders = [], []
        for version in versions:
            env = gym.make(versioned_id(base_id, version))
            episodes = [run(env, kind, seed) for kind in KINDS for seed in seeds]
            env.close()
            for kind in KINDS:
                kept = counted(episodes, kind)
                note = "" if kind == "standing" else f" ({len(kept)}/{len(seeds)})"
                cells.append(_spread([e.ret for e in kept]) + note)
            holds[version] += order_holds(episodes)
            orders.append("yes" if order_holds(episodes) else "**no**")
        lines.append(f"| `{base_id.removesuffix('-v0')}` | " + " | ".join(cells + orders) + " |")
        print(lines[-1], flush=True)
    return lines, holds, time.perf_counter() - started


def start_success_table(episodes: int) -> list[str]:
    """The thesis rule's Start success rate under v0 and v1 (v1 adds Walk's mean speed) on seeds 0 … episodes − 1,
    from the same episodes (the versions differ in reward and success only), and the slowest v0 success."""
    lines = ["| ID | success v0 | success v1 | slowest v0 success (m/s) |", "| --- | --- | --- | --- |"]
    for base_id in [b for b in BASE_IDS if b.endswith("Start-v0")]:
        env, judge = gym.make(base_id), gym.make(versioned_id(base_id, 1)).unwrapped.task
        v0 = v1 = 0
        slowest = math.inf
        for seed in range(episodes):
            episode = run(env, "success", seed)
            summary = env.unwrapped.episode_summary()
            v0 += episode.success
            v1 += bool(judge.is_success(summary))
            if episode.success:
                slowest = min(slowest, summary.distance / summary.duration)
        env.close()
        lines.append(f"| `{base_id.removesuffix('-v0')}` | {v0 / episodes:.2f} | {v1 / episodes:.2f} | {slowest:.2f} |")
        print(lines[-1], flush=True)
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--start-seeds", type=int, default=50, help="episodes of the Start success table")
    parser.add_argument("--out", type=Path, default=Path("docs/rewards.md"))
    args = parser.parse_args()
    if args.start_seeds < 1:
        parser.error("--start-seeds must be at least 1")
    warnings.filterwarnings("ignore", message=".*is out of date")  # Gymnasium on -v0, which this compares
    order, holds, seconds = order_table(args.seeds)
    start = start_success_table(args.start_seeds)
    text = TEMPLATE.format(seeds=" ".join(map(str, args.seeds)), start_seeds=args.start_seeds,
                           last_start_seed=args.start_seeds - 1,
                           fall_after=FALL_AFTER_STEPS, rest=REST_HALF_ANGLE, order="\n".join(order),
                           start="\n".join(start), seconds=seconds, ids=len(BASE_IDS),
                           holds=", ".join(f"v{v} on {n}" for v, n in holds.items()))
    args.out.write_text(text)
    print(f"wrote {args.out}")


TEMPLATE = """# Rewards whose order agrees with success

Generated by `python scripts/reward_order.py --seeds {seeds} --start-seeds {start_seeds}` (the order table took
{seconds:.0f} s). The reward terms and versions: `biped_envs.tasks`.

## Design
A task's success is walking (no fall, enough steps, not at rest at the end, and on `Walk` and, from v1, `Start` a
mean speed of half the target). The reward should order episodes the same way: an episode that succeeds must earn
more than one that falls, and standing still must earn no more than a start that walks a few steps and falls.

- **v0** pays an alive bonus every control step the walker is up (1 on `Passive`, 0.2 on level ground), as Gymnasium's
  Walker2d pays `healthy_reward` and dm_control's walker its `stand` factor. Standing still then earns the bonus for
  the whole episode (200 on a 10 s level-ground episode, 1000 on `Passive`), more than a start that walks three
  steps and falls: PPO on `CompassGaitStart-v0` and `FootedWalkerStart-v0` learns to stand (issue 14).
- **v1** pays progress and nothing for time: no alive bonus (`healthy_reward` 0 unless given). What is left is
  the progress term, less energy and control costs. On `Passive` it is Walker2d's `forward_reward`, Δx/dt: the return
  is the distance over `dt`. On level ground it is the speed term `max(−1, 1 − |v − v*|/v*)`, which is `v/v*` for
  `−v* ≤ v ≤ v*` (the return is then the distance over `v*·dt`: rocking in place that slowly earns nothing) and peaks at the
  target speed (dm_control's `move` reward likewise saturates at its `move_speed`; ours falls again above it, since
  the task is to walk at v*). Standing still earns 0, a fall the distance its few steps covered (less what the
  fall's overspeed costs), a success the most, because it walks the farthest. v1 also gives `Start` the mean-speed
  condition of `Walk`, so that a shuffle of a few steps is not a start.

## Returns
Mean [min, max] over seeds {seeds}; *falling*: the `thesis` rule for {fall_after} heel strikes, then the swing leg held
back at the full hip torque (the count: the episodes that fell); *success*: the `thesis` rule's episodes that met
the task's success (the count); *standing*: from rest at ±{rest} rad (`Start`: its own reset), zero hip and ankle
torques (the knee gait holds knees and torso). *Order*: every success above every fall, every fall at least every
standing episode. It holds for {holds} of the {ids} IDs. Standing on `Recover` is pushed about (v0: the alive
bonus until it falls, if it does; v1: the pushes' overspeed costs a little).

{order}

## Start success with the mean-speed condition
The `thesis` rule on seeds 0 … {last_start_seed} of each Start task, judged by v0's and v1's success (the same
episodes); the last column is the mean speed of the slowest episode v0 counts as a start (v1 asks for 0.25 m/s).

{start}
"""


if __name__ == "__main__":
    main()

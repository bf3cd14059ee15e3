"""Seeded episodes of any policy with SB3's ``predict`` on any biped_envs env, and the metrics every report uses.

One code path measures rules and learned policies alike, from the ``info`` contract of docs/conventions.md.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import asdict, dataclass, field

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)


@dataclass
class EpisodeRecord:
    """What one episode did."""

    seed: int
    success: bool
    fall_reason: str
    steps_taken: int
    distance: float
    duration: float
    positive_work: float
    cot: float
    zmp_violation_fraction: float  # control steps whose ZMP was outside the support polygon
    slipped: bool
    zmp_range: tuple[float, float]  # min and max ZMP over the loaded control steps
    trace: dict[str, list] = field(default_factory=dict, repr=False)

    @property
    def mean_speed(self) -> float:
        return self.distance / self.duration if self.duration > 0 else 0.0

    def as_row(self) -> dict:
        row = asdict(self)
        row.pop("trace")
        row["zmp_min"], row["zmp_max"] = row.pop("zmp_range")
        row["mean_speed"] = self.mean_speed
        return row


def episode_actor(policy):
    """``obs -> action`` for one episode of ``policy`` (SB3 ``predict``, deterministic), following SB3's protocol
    for policies with memory (recurrent ones, rules that remember): the returned state goes back in, and
    ``episode_start`` is True on the first call only. Make one per episode."""
    state, episode_start = None, np.ones(1, dtype=bool)

    def act(obs):
        nonlocal state, episode_start
        action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        episode_start = np.zeros(1, dtype=bool)
        return action

    return act


def run_episode(env: gym.Env, policy, seed: int, record_trace: bool = False, on_step=None) -> EpisodeRecord:
    """Run one episode of ``policy`` (SB3 ``predict``) from ``env.reset(seed=seed)``; ``on_step(obs, info)``, if
    given, is called after every step (for what a study reads off the env as it goes)."""
    obs, info = env.reset(seed=seed)
    dt = env.unwrapped.dt
    steps = outside = 0
    slipped = False
    zmp_low, zmp_high = math.inf, -math.inf
    trace: dict[str, list] = {"time": [], "theta_st": [], "theta_sw": [], "dtheta_st": [], "dtheta_sw": [],
                              "zmp": [], "phase": []}
    act = episode_actor(policy)
    while True:
        obs, _, terminated, truncated, info = env.step(act(obs))
        steps += 1
        if not info["fallen"]:
            zmp_low, zmp_high = min(zmp_low, info["zmp"]), max(zmp_high, info["zmp"])
            outside += not info["zmp_in_support"]
        slipped |= info["slip"]
        if on_step is not None:
            on_step(obs, info)
        if record_trace:
            for key, value in zip(("theta_st", "theta_sw", "dtheta_st", "dtheta_sw"), obs[:4]):
                trace[key].append(float(value))
            trace["time"].append(steps * dt)
            trace["zmp"].append(info["zmp"])
            trace["phase"].append(info["phase"])
        if terminated or truncated:
            break
    return EpisodeRecord(seed=seed, success=bool(info["is_success"]), fall_reason=info["fall_reason"],
                         steps_taken=int(info["steps_taken"]), distance=float(info["distance"]),
                         duration=steps * dt, positive_work=float(info["positive_work"]), cot=float(info["cot"]),
                         zmp_violation_fraction=outside / steps, slipped=slipped,
                         zmp_range=(zmp_low, zmp_high) if zmp_low <= zmp_high else (math.nan, math.nan),
                         trace=trace if record_trace else {})


def run_episodes(env_id: str, policy_factory, seeds, env_kwargs: dict | None = None,
                 trace_first: bool = False) -> list[EpisodeRecord]:
    """``policy_factory(env)`` builds the policy for the env; one episode per seed (the first one with its trace
    when ``trace_first``)."""
    env = gym.make(env_id, **(env_kwargs or {}))
    policy = policy_factory(env)
    records = [run_episode(env, policy, int(seed), record_trace=trace_first and i == 0)
               for i, seed in enumerate(seeds)]
    env.close()
    return records


def summarise(records: list[EpisodeRecord]) -> dict:
    """The report's row for a set of episodes: rates and means (COT over the episodes that travelled)."""
    travelled = [r.cot for r in records if r.distance > 0.05 and math.isfinite(r.cot)]
    falls = Counter(r.fall_reason for r in records if r.fall_reason)
    return {
        "episodes": len(records),
        "success_rate": float(np.mean([r.success for r in records])),
        "distance": float(np.mean([r.distance for r in records])),
        "mean_speed": float(np.mean([r.mean_speed for r in records])),
        "cot": float(np.median(travelled)) if travelled else math.nan,
        "falls": dict(sorted(falls.items())),
        "zmp_violations": float(np.mean([r.zmp_violation_fraction for r in records])),
        "slip_rate": float(np.mean([r.slipped for r in records])),
    }


def format_falls(falls: dict) -> str:
    return ", ".join(f"{reason} {count}" for reason, count in falls.items()) or "–"

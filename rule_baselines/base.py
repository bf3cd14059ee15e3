"""What every rule policy shares: stable-baselines3's ``predict`` on single or batched observations.

A rule is built from the environment it will run in (it reads the walker's parameters and torque limits from
``env.unwrapped``) and at run time sees only the observation, as a learned policy does. Subclasses implement
``torques(obs)``: the physical torques (N·m) ``[hip, stance_ankle, trailing_ankle]`` in the convention of
docs/conventions.md for one observation; ``predict`` normalises them by the env's torque limits (saturating at ±1,
as the actuators would).
"""

from __future__ import annotations

import numpy as np

from biped_envs.models.params import CompassGaitParams

# Observation layout of the walker envs (CompassGaitEnv's docstring).
OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW, OBS_BETA, OBS_DBETA, OBS_DOUBLE, OBS_HEEL_RAISED = range(8)


class RulePolicy:
    """Base class: a scripted policy with the stable-baselines3 ``predict`` interface."""

    name = "rule"

    def __init__(self, env) -> None:
        base = env.unwrapped
        self.params: CompassGaitParams = base.params
        # The first three action entries of every walker env are hip, stance ankle, trailing ankle.
        self.torque_limits = np.asarray(base.torque_limits, dtype=np.float64)[:3]
        self.action_space = env.action_space
        self.observation_space = env.observation_space

    def torques(self, obs: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Actions for one observation ``(8,)`` or a batch ``(n, 8)``; ``state`` is passed through (rules are
        memoryless)."""
        obs = np.asarray(observation, dtype=np.float64)
        batch = obs.reshape(-1, obs.shape[-1])
        actions = np.empty((batch.shape[0], 3), dtype=np.float32)
        for i, row in enumerate(batch):
            actions[i] = self.normalise(self.torques(row))
        return (actions if obs.ndim == 2 else actions[0]), state

    def normalise(self, torques: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            scaled = np.where(self.torque_limits > 0, torques / self.torque_limits, 0.0)
        return np.clip(scaled, -1.0, 1.0)

"""Residual PPO: the action is a rule's action plus a learned correction (Johannink et al. 2019, Silver et al. 2018).

``ResidualRuleWrapper`` turns a walker env into the env PPO learns the correction on: its action is the correction
``c`` in ``[-1, 1]^n``, and the walker receives ``clip(rule(obs) + scale · c, -1, 1)``; its observation is the
walker's, with the rule's action appended (``observe_rule_action``, the default), so the learner sees what it
corrects. The rule keeps its memory across the episode as ``predict`` asks (``state`` back in, ``episode_start`` at
resets: rule_baselines.base). With ``c = 0`` the wrapped env replays the rule exactly, and ``start_at_rule`` makes
that PPO's starting policy: the mean of the action head is exactly zero (zero weights and bias), so a deterministic
policy is the rule and the stochastic one explores around it with the ``log_std_init`` of the YAML.

``ResidualPolicy`` is the trained agent outside the wrapper (``agents.evaluate``): the rule and the saved PPO model
behind one ``predict`` on the walker's own observations, with the rule's memory as SB3's ``state``.

The settings are the ``residual`` entry of ``agents/hyperparams/residual_ppo.yml`` (``rule``, ``scale``,
``observe_rule_action``), saved with the run in ``config.yml``.
"""

from __future__ import annotations

from functools import partial

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

import rule_baselines

DEFAULTS = {"rule": "thesis", "scale": 0.5, "observe_rule_action": True}


def rule_settings(name: str, entry: dict | None, defaults: dict) -> dict:
    """A rule-based learner's settings (``name``: the hyperparameter entry's key) over ``defaults``: known keys
    only, and a rule that ``rule_baselines`` has."""
    merged = {**defaults, **(entry or {})}
    unknown = sorted(set(merged) - set(defaults))
    if unknown:
        raise ValueError(f"{name} settings must be among {sorted(defaults)}, got {unknown}")
    if merged["rule"] not in rule_baselines.RULES:
        raise ValueError(f"{name} rule must be one of {sorted(rule_baselines.RULES)}, got {merged['rule']!r}")
    return merged


def settings(entry: dict | None) -> dict:
    """The residual settings of a hyperparameter entry, with defaults, validated."""
    merged = rule_settings("residual", entry, DEFAULTS)
    if not 0.0 < float(merged["scale"]) <= 2.0:
        raise ValueError(f"residual scale must be in (0, 2] (action units per unit correction), "
                         f"got {merged['scale']}")
    return merged


def corrected(rule_action: np.ndarray, correction: np.ndarray, scale: float) -> np.ndarray:
    """The walker's action: the rule's plus ``scale`` times the correction (clipped to [-1, 1]), in [-1, 1]."""
    correction = np.clip(np.asarray(correction, dtype=np.float32), -1.0, 1.0)
    return np.clip(rule_action + np.float32(scale) * correction, -1.0, 1.0).astype(np.float32)


def augmented(obs: np.ndarray, rule_action: np.ndarray, observe_rule_action: bool) -> np.ndarray:
    """The learner's observation: the walker's, then (if ``observe_rule_action``) the rule's action."""
    if not observe_rule_action:
        return obs
    return np.concatenate([np.asarray(obs, dtype=np.float64), np.asarray(rule_action, dtype=np.float64)], axis=-1)


class ResidualRuleWrapper(gym.Wrapper):
    """A walker env whose action is a correction to ``rule``'s action (module docstring).

    :param env: a biped_envs walker env (any wrappers; the rule reads ``env.unwrapped``).
    :param rule: a name in ``rule_baselines.RULES``.
    :param scale: action units per unit of correction, in (0, 2]; 2 lets the correction reach any action.
    :param observe_rule_action: append the rule's action to the observation.
    """

    def __init__(self, env: gym.Env, rule: str = DEFAULTS["rule"], scale: float = DEFAULTS["scale"],
                 observe_rule_action: bool = DEFAULTS["observe_rule_action"]) -> None:
        super().__init__(env)
        config = settings({"rule": rule, "scale": scale, "observe_rule_action": observe_rule_action})
        self.rule = rule_baselines.make(config["rule"], env)
        self.scale = float(config["scale"])
        self.observe_rule_action = bool(config["observe_rule_action"])
        n_actions = env.action_space.shape[0]
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_actions,), dtype=np.float32)
        if self.observe_rule_action:
            base = env.observation_space
            self.observation_space = spaces.Box(np.concatenate([base.low, -np.ones(n_actions)]),
                                                np.concatenate([base.high, np.ones(n_actions)]), dtype=np.float64)
        self._rule_action = np.zeros(n_actions, dtype=np.float32)
        self._rule_state = None
        self._episode_start = True

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = self.env.reset(seed=seed, options=options)
        self._rule_state, self._episode_start = None, True
        return self._observe(obs), info

    def step(self, correction):
        action = corrected(self._rule_action, correction, self.scale)
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["rule_action"] = self._rule_action
        info["applied_action"] = action
        return self._observe(obs), reward, terminated, truncated, info

    def _observe(self, obs: np.ndarray) -> np.ndarray:
        """Ask the rule for its action at ``obs`` (the action the correction will be added to)."""
        self._rule_action, self._rule_state = self.rule.predict(obs, state=self._rule_state,
                                                                episode_start=np.array([self._episode_start]))
        self._episode_start = False
        return augmented(obs, self._rule_action, self.observe_rule_action)


def env_wrapper(run: dict):
    """``env -> ResidualRuleWrapper(env, ...)`` for a run whose settings have a ``residual`` entry, else None."""
    if "residual" not in run:
        return None
    return partial(ResidualRuleWrapper, **settings(run["residual"]))


def start_at_rule(model) -> None:
    """Make PPO's initial policy mean exactly zero correction: zero the action head (weights and bias)."""
    with torch.no_grad():
        model.policy.action_net.weight.zero_()
        model.policy.action_net.bias.zero_()


class ResidualPolicy:
    """A trained residual agent on the walker's own observations: ``rule`` plus ``learner``'s correction.

    :param rule: the rule policy built for the env.
    :param learner: the correction policy with SB3's ``predict`` on augmented observations
        (``agents.policies.PPOPolicy``: the saved model and its VecNormalize statistics).
    """

    def __init__(self, rule, learner, scale: float, observe_rule_action: bool) -> None:
        self.rule, self.learner = rule, learner
        self.scale, self.observe_rule_action = float(scale), bool(observe_rule_action)

    @classmethod
    def for_env(cls, env, learner, entry: dict) -> ResidualPolicy:
        config = settings(entry)
        return cls(rule_baselines.make(config["rule"], env), learner, config["scale"],
                   config["observe_rule_action"])

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Action for one observation (or a batch); ``state`` is the rule's memory."""
        rule_action, state = self.rule.predict(observation, state=state, episode_start=episode_start)
        correction, _ = self.learner.predict(augmented(observation, rule_action, self.observe_rule_action),
                                             deterministic=deterministic)
        return corrected(rule_action, correction, self.scale), state

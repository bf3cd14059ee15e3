"""Policies named on the command line: ``rule:<name>`` (rule_baselines), or ``<algo>:<run folder or model zip>`` for
a trained agent, ``<algo>`` one of ``LEARNED`` (``residual_ppo``'s model is the correction to its rule:
``agents.residual.ResidualPolicy`` puts the two together).

A PPO policy is loaded as ``agents.runfolder`` says: the model rebuilt from the run's validated ``config.yml``,
only its weights read from the zip, its VecNormalize statistics from plain arrays; nothing in the folder runs.
"""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import DummyVecEnv

import rule_baselines
from agents import runfolder
from agents.residual import ResidualPolicy, env_wrapper
from agents.runfolder import RunFolderError

#: Trained-agent kinds: each is a saved SB3 PPO model (``agents.runfolder.ALGOS``).
LEARNED = ("ppo", "residual_ppo", "bc_ppo")


class PPOPolicy:
    """A saved model with the VecNormalize statistics it was trained with, behind SB3's ``predict`` on raw
    observations (the statistics are applied here, frozen, as VecNormalize(training=False) would).

    :param model_path: the weights (``model.zip``, ``best_model.zip`` or ``checkpoints/step_N.zip``).
    :param run: the run folder whose ``config.yml`` describes the model.
    """

    def __init__(self, model_path: Path, run: Path) -> None:
        self.config = runfolder.read_config(run)
        self.env_id = self.config["env_id"]
        env = runfolder.model_env(self.config)
        self.model = runfolder.make_model(self.config, DummyVecEnv([lambda: env]), seeded=False)
        self.model.get_env().close()
        weights = runfolder.read_weights(model_path)
        runfolder.load_weights(self.model, weights, model_path, with_optimizer=False)
        self.stats = None
        if self.config["hyperparams"].get("normalize"):
            stats_path = runfolder.stats_path_for(model_path)
            self.stats = runfolder.read_stats(stats_path, self.model.observation_space.shape)
            if self.stats["timesteps"] != weights.num_timesteps:
                raise RunFolderError(f"{stats_path} (step {self.stats['timesteps']}) does not belong to {model_path} "
                                     f"(step {weights.num_timesteps})")

    def check_env(self, env_id: str, env: gym.Env, transfer: bool) -> None:
        """Refuse an env other than the one trained on, unless ``transfer`` (and then its spaces must fit)."""
        if env_id != self.env_id and not transfer:
            raise RunFolderError(f"the policy was trained on {self.env_id}, not {env_id}: pass --transfer to "
                                 "evaluate it there anyway")
        wrapper = env_wrapper(self.config["hyperparams"])
        env = env if wrapper is None else wrapper(env)  # a residual model sees the rule's action too
        for name, ours, theirs in (("observation", self.model.observation_space, env.observation_space),
                                   ("action", self.model.action_space, env.action_space)):
            if ours.shape != theirs.shape:
                raise RunFolderError(f"the policy trained on {self.env_id} has {name}s of shape {ours.shape}; "
                                     f"{env_id} has {theirs.shape}")

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        if self.stats is None or not self.stats["norm_obs"]:
            return obs
        scaled = (obs - self.stats["obs_mean"]) / np.sqrt(self.stats["obs_var"] + self.stats["epsilon"])
        return np.clip(scaled, -self.stats["clip_obs"], self.stats["clip_obs"])

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = self.normalise(np.asarray(observation, dtype=np.float64))
        return self.model.predict(obs.astype(np.float32), state, episode_start, deterministic)


@dataclass
class PolicySpec:
    """One named policy: a rule, or one or more PPO runs (training seeds) of the same configuration."""

    label: str
    kind: str  # "rule" or "ppo" (a saved SB3 PPO model)
    target: str  # rule name, or the run folders / zips
    runs: list[Path]
    algo: str = "ppo"  # for kind "ppo": one of LEARNED
    loaded: dict[Path, PPOPolicy] = field(default_factory=dict, repr=False)

    def load(self) -> list[PPOPolicy]:
        """Load every run now (they are kept for ``build``)."""
        for run in self.runs:
            if run not in self.loaded:
                self.loaded[run] = load_ppo(run)
        return [self.loaded[run] for run in self.runs]

    def build(self, env, run: Path | None = None):
        if self.kind == "rule":
            return rule_baselines.make(self.target, env)
        run = run if run is not None else self.runs[0]
        if run not in self.loaded:
            self.loaded[run] = load_ppo(run)
        learner = self.loaded[run]
        if self.algo == "residual_ppo":
            return ResidualPolicy.for_env(env, learner, learner.config["hyperparams"]["residual"])
        return learner


def model_and_run(path: Path) -> tuple[Path, Path]:
    """(weights, run folder): a run folder gives its final ``model.zip``; a zip gives itself and the run folder it
    lies in (``checkpoints/`` lies in the run folder)."""
    if path.is_dir():
        return path / "model.zip", path
    if path.suffix != ".zip":
        raise ValueError(f"ppo: expects a run folder or a .zip model, got {path}")
    return path, path.parent.parent if path.parent.name == "checkpoints" else path.parent


def load_ppo(path: Path) -> PPOPolicy:
    model, run = model_and_run(Path(path))
    if not model.exists():
        raise ValueError(f"no model at {model}")
    return PPOPolicy(model, run)


def parse_policy(spec: str) -> PolicySpec:
    """``rule:<name>``, or ``<algo>:<path>[,<path>...]`` (``algo`` in ``LEARNED``) where each path (globs allowed,
    absolute or relative) is one training seed."""
    kind, _, target = spec.partition(":")
    if kind == "rule":
        if target not in rule_baselines.RULES:
            raise ValueError(f"rule must be one of {sorted(rule_baselines.RULES)}, got {target!r}")
        return PolicySpec(label=spec, kind="rule", target=target, runs=[])
    if kind in LEARNED:
        runs: list[Path] = []
        for part in target.split(","):
            runs.extend(sorted(Path(p) for p in glob.glob(part)) if glob.has_magic(part) else [Path(part)])
        if not runs:
            raise ValueError(f"{kind}: no run matches {target!r}")
        for run in runs:
            model, folder = model_and_run(run)
            if not model.exists():
                raise ValueError(f"{kind}: no model at {run}")
            # a residual model acts on augmented observations: only its own prefix can run it
            trained_as = runfolder.read_config(folder)["algo"]
            if (kind == "residual_ppo") != (trained_as == "residual_ppo"):
                raise ValueError(f"{kind}: {run} was trained as {trained_as}")
        label = spec if len(runs) == 1 else \
            f"{kind}:{os.path.commonprefix([str(r) for r in runs])}* ({len(runs)} seeds)"
        return PolicySpec(label=label, kind="ppo", target=target, runs=runs, algo=kind)
    raise ValueError(f"a policy is 'rule:<name>' or '<algo>:<path>' with algo one of {list(LEARNED)}, got {spec!r}")


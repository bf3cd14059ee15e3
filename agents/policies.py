"""Policies named on the command line: ``rule:<name>`` (rule_baselines), or ``<algo>:<run folder or model zip>`` for
a trained agent, ``<algo>`` one of ``LEARNED`` (``residual_ppo``'s model is the correction to its rule:
agents.residual.ResidualPolicy puts the two together)."""

from __future__ import annotations

import os
import pickle
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecNormalize

import rule_baselines
from agents.residual import ResidualPolicy

#: Trained-agent kinds: each is a saved SB3 PPO model (agents.train.ALGOS).
LEARNED = ("ppo", "residual_ppo", "bc_ppo")


class PPOPolicy:
    """A saved SB3 model with the VecNormalize statistics it was trained with, behind SB3's ``predict`` on raw
    observations (the statistics are applied here, frozen, as VecNormalize(training=False) would)."""

    def __init__(self, model_path: Path, stats_path: Path | None) -> None:
        self.model = PPO.load(model_path, device="cpu")
        self.obs_rms = None
        if stats_path is not None and stats_path.exists():
            stats = _load_stats(stats_path)
            self.obs_rms, self.clip_obs, self.epsilon = stats.obs_rms, stats.clip_obs, stats.epsilon

    def normalise(self, obs: np.ndarray) -> np.ndarray:
        if self.obs_rms is None:
            return obs
        return np.clip((obs - self.obs_rms.mean) / np.sqrt(self.obs_rms.var + self.epsilon), -self.clip_obs,
                       self.clip_obs)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = self.normalise(np.asarray(observation, dtype=np.float64))
        return self.model.predict(obs.astype(np.float32), state, episode_start, deterministic)


def _load_stats(path: Path) -> VecNormalize:
    """VecNormalize statistics without an env (VecNormalize.load insists on one; the pickle does not)."""
    with open(path, "rb") as handle:
        return pickle.load(handle)


@dataclass
class PolicySpec:
    """One named policy: a rule, or one or more PPO runs (training seeds) of the same configuration."""

    label: str
    kind: str  # "rule" or "ppo" (a saved SB3 PPO model)
    target: str  # rule name, or the run folders / zips
    runs: list[Path]
    algo: str = "ppo"  # for kind "ppo": one of LEARNED

    def build(self, env, run: Path | None = None):
        if self.kind == "rule":
            return rule_baselines.make(self.target, env)
        path = run if run is not None else self.runs[0]
        if self.algo == "residual_ppo":
            return ResidualPolicy.for_env(env, load_ppo(path), residual_settings(path))
        return load_ppo(path)


def residual_settings(path: Path) -> dict | None:
    """The ``residual`` settings in the ``config.yml`` of the run that ``path`` (a run folder, or a zip in it or in
    its checkpoints/) belongs to; None for a run without them or without a config.yml."""
    path = Path(path)
    for folder in (path,) if path.is_dir() else (path.parent, path.parent.parent):
        if (folder / "config.yml").exists():
            return yaml.safe_load((folder / "config.yml").read_text())["hyperparams"].get("residual")
    return None


def model_and_stats(path: Path) -> tuple[Path, Path | None]:
    """A run folder gives its final ``model.zip`` and ``vecnormalize.pkl``; a zip gives itself and the statistics
    beside it (``<stem>_vecnormalize.pkl``, or ``vecnormalize.pkl`` for ``model.zip``, ``best_vecnormalize.pkl``
    for ``best_model.zip``)."""
    if path.is_dir():
        return path / "model.zip", path / "vecnormalize.pkl"
    if path.suffix != ".zip":
        raise ValueError(f"ppo: expects a run folder or a .zip model, got {path}")
    for candidate in (path.with_name(path.stem + "_vecnormalize.pkl"),
                      path.with_name(path.stem.replace("model", "vecnormalize") + ".pkl")):
        if candidate.exists():
            return path, candidate
    return path, None


def load_ppo(path: Path) -> PPOPolicy:
    model, stats = model_and_stats(Path(path))
    if not model.exists():
        raise ValueError(f"no model at {model}")
    return PPOPolicy(model, stats)


def parse_policy(spec: str) -> PolicySpec:
    """``rule:<name>``, or ``<algo>:<path>[,<path>...]`` (``algo`` in ``LEARNED``) where each path (globs allowed) is
    one training seed."""
    kind, _, target = spec.partition(":")
    if kind == "rule":
        if target not in rule_baselines.RULES:
            raise ValueError(f"rule must be one of {sorted(rule_baselines.RULES)}, got {target!r}")
        return PolicySpec(label=spec, kind="rule", target=target, runs=[])
    if kind in LEARNED:
        runs: list[Path] = []
        for part in target.split(","):
            matches = sorted(Path().glob(part)) if any(c in part for c in "*?[") else [Path(part)]
            runs.extend(matches)
        if not runs:
            raise ValueError(f"{kind}: no run matches {target!r}")
        for run in runs:
            if not model_and_stats(run)[0].exists():
                raise ValueError(f"{kind}: no model at {run}")
        for run in runs:  # a residual model acts on augmented observations: only its own prefix can run it
            if (kind == "residual_ppo") != (residual_settings(run) is not None):
                raise ValueError(f"{kind}: {run} was {'not ' * (kind == 'residual_ppo')}trained as residual_ppo "
                                 "(the 'residual' settings in its config.yml)")
        label = spec if len(runs) == 1 else \
            f"{kind}:{os.path.commonprefix([str(r) for r in runs])}* ({len(runs)} seeds)"
        return PolicySpec(label=label, kind="ppo", target=target, runs=runs, algo=kind)
    raise ValueError(f"a policy is 'rule:<name>' or '<algo>:<path>' with algo one of {list(LEARNED)}, got {spec!r}")

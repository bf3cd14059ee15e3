"""Hyperparameters from ``agents/hyperparams/<algo>.yml`` (the RL Zoo's layout: one entry per env ID)."""

from __future__ import annotations

import copy
from pathlib import Path

import yaml

HYPERPARAMS_DIR = Path(__file__).parent / "hyperparams"
# Keys of an entry that configure the run rather than the algorithm's constructor (``residual``: agents.residual,
# ``warm_start``: agents.warm_start).
RUN_KEYS = ("n_envs", "n_timesteps", "normalize", "policy", "residual", "warm_start")


def load_all(algo: str = "ppo") -> dict[str, dict]:
    path = HYPERPARAMS_DIR / f"{algo}.yml"
    if not path.exists():
        raise ValueError(f"algo must be one of {sorted(p.stem for p in HYPERPARAMS_DIR.glob('*.yml'))}, "
                         f"got {algo!r}")
    with open(path) as handle:
        entries = yaml.safe_load(handle)
    entries.pop("defaults", None)
    return entries


def hyperparams_for(env_id: str, algo: str = "ppo") -> dict:
    """The entry for ``env_id`` (a deep copy, safe to modify)."""
    entries = load_all(algo)
    if env_id not in entries:
        raise ValueError(f"no {algo} hyperparameters for {env_id!r} in {HYPERPARAMS_DIR / (algo + '.yml')}")
    return copy.deepcopy(entries[env_id])


def split(hyperparams: dict) -> tuple[dict, dict]:
    """(run settings, algorithm kwargs)."""
    run = {key: hyperparams[key] for key in RUN_KEYS if key in hyperparams}
    algo_kwargs = {key: value for key, value in hyperparams.items() if key not in RUN_KEYS}
    return run, algo_kwargs

"""PPO warm-started from a rule: behaviour cloning on the rule's episodes, optional DAgger rounds, then PPO.

``pretrain`` runs before PPO's first update on a fresh run:

1. **Demonstrations.** ``episodes`` episodes of the rule (``rule_baselines.make(rule, env)``) on seeds of their own
   (``DEMO_SEED`` + ``SEED_STRIDE``·seed + i, apart from the training, EvalCallback and ``agents.evaluate`` seeds).
2. **Statistics.** The VecNormalize observation statistics are set to the demonstrations' mean and variance (count:
   their number of transitions) and the return statistics to their discounted returns, as VecNormalize would have
   measured them; the policy is cloned on observations normalised with exactly these statistics, and PPO goes on
   updating them from there.
3. **Cloning.** Adam on the MSE between SB3's policy mean and the rule's action (the actor), and between the value
   head and the normalised discounted return-to-go (the critic, so that PPO's first advantages are not those of
   an untrained critic, which would undo the clone). ``log_std`` keeps the YAML's ``log_std_init``. The last
   ``holdout`` fraction of the episodes is held out and its loss reported.
4. **DAgger** (Ross et al. 2011), ``dagger_rounds`` times: the cloned policy drives ``dagger_episodes`` episodes,
   the rule labels every state it visits (following the learner's trajectory, with its own memory), the labels join
   the data set and the policy is cloned again. PPO starts from the clone of the round that succeeds most often on
   the check episodes (ties: the lowest held-out loss): on these knife-edge gaits a clone's success is not
   monotone in its imitation loss.

Everything measured goes to ``warm_start.json`` in the run folder: the losses before and after cloning, the
cloned policy's success on ``check_episodes`` held-out seeds after each round, and the round kept. The settings
are the ``warm_start`` entry of ``agents/hyperparams/bc_ppo.yml``, saved with the run in ``config.yml``.
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from pathlib import Path

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.vec_env import VecNormalize

import rule_baselines
from agents.residual import rule_settings
from biped_envs.evaluation import episode_actor

DEFAULTS = {"rule": "thesis", "episodes": 20, "epochs": 30, "batch_size": 256, "learning_rate": 1.0e-3,
            "holdout": 0.1, "dagger_rounds": 0, "dagger_episodes": 10, "check_episodes": 10, "value": True}
#: Seeds of training seed s: demonstrations from DEMO_SEED + SEED_STRIDE·s, the cloned policy's check from
#: CHECK_OFFSET above, DAgger's from DAGGER_OFFSET above (training envs use s…s+n_envs, EvalCallback s+10000, the
#: evaluation 10000…).
DEMO_SEED, SEED_STRIDE, CHECK_OFFSET, DAGGER_OFFSET = 1_000_000, 100_000, 30_000, 60_000


def settings(entry: dict | None) -> dict:
    """The warm-start settings of a hyperparameter entry, with defaults, validated."""
    merged = rule_settings("warm_start", entry, DEFAULTS)
    for key in ("episodes", "epochs", "batch_size"):
        if int(merged[key]) < 1:
            raise ValueError(f"warm_start {key} must be >= 1, got {merged[key]}")
    for key in ("dagger_rounds", "dagger_episodes", "check_episodes"):
        if int(merged[key]) < 0:
            raise ValueError(f"warm_start {key} must be >= 0, got {merged[key]}")
    for key, limit in (("episodes", CHECK_OFFSET), ("check_episodes", DAGGER_OFFSET - CHECK_OFFSET)):
        if int(merged[key]) > limit:
            raise ValueError(f"warm_start {key} must be <= {limit} (its block of seeds), got {merged[key]}")
    if int(merged["dagger_rounds"]) * int(merged["dagger_episodes"]) > SEED_STRIDE - DAGGER_OFFSET:
        raise ValueError(f"warm_start dagger_rounds x dagger_episodes must be <= {SEED_STRIDE - DAGGER_OFFSET} "
                         "(its block of seeds)")
    if not 0.0 <= float(merged["holdout"]) < 1.0:
        raise ValueError(f"warm_start holdout must be in [0, 1), got {merged['holdout']}")
    if not float(merged["learning_rate"]) > 0.0:
        raise ValueError(f"warm_start learning_rate must be > 0, got {merged['learning_rate']}")
    return merged


@dataclass
class Rollouts:
    """Transitions of whole episodes: observations, the rule's action at each (the label), rewards, and the index
    of the episode each belongs to; ``successes``: one per episode."""

    obs: np.ndarray
    labels: np.ndarray
    rewards: np.ndarray
    episode: np.ndarray
    successes: list[bool]

    def __add__(self, other: Rollouts) -> Rollouts:
        offset = self.episode.max() + 1 if len(self.episode) else 0
        return Rollouts(np.concatenate([self.obs, other.obs]), np.concatenate([self.labels, other.labels]),
                        np.concatenate([self.rewards, other.rewards]),
                        np.concatenate([self.episode, other.episode + offset]), self.successes + other.successes)

    def returns_to_go(self, gamma: float) -> np.ndarray:
        """Discounted return from every transition to the end of its episode."""
        out = np.empty_like(self.rewards)
        running = 0.0
        for t in range(len(self.rewards) - 1, -1, -1):
            if t == len(self.rewards) - 1 or self.episode[t + 1] != self.episode[t]:
                running = 0.0
            running = self.rewards[t] + gamma * running
            out[t] = running
        return out


def rollouts(env_id: str, env_kwargs: dict, rule: str, seeds, actor=None) -> Rollouts:
    """Episodes on ``seeds`` labelled by ``rule``; driven by the rule itself, or by ``actor`` (an SB3-``predict``
    policy on the env's observations) with the rule following along (DAgger)."""
    env = gym.make(env_id, **env_kwargs)
    labeller = rule_baselines.make(rule, env)
    obs_list, labels, rewards, episode, successes = [], [], [], [], []
    for index, seed in enumerate(seeds):
        obs, _ = env.reset(seed=int(seed))
        label_of = episode_actor(labeller)
        act = None if actor is None else episode_actor(actor)
        while True:
            label = label_of(obs)
            action = label if act is None else act(obs)
            obs_list.append(obs)
            labels.append(label)
            episode.append(index)
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(reward)
            if terminated or truncated:
                successes.append(bool(info["is_success"]))
                break
    env.close()
    return Rollouts(np.asarray(obs_list, dtype=np.float64), np.asarray(labels, dtype=np.float32),
                    np.asarray(rewards, dtype=np.float64), np.asarray(episode), successes)


def set_statistics(venv: VecNormalize, data: Rollouts, gamma: float) -> None:
    """VecNormalize's running statistics as they would be after seeing ``data``."""
    venv.obs_rms.mean = data.obs.mean(axis=0)
    venv.obs_rms.var = data.obs.var(axis=0)
    venv.obs_rms.count = float(len(data.obs))
    if venv.norm_reward:
        # VecNormalize's return estimate: the discounted sum of rewards so far in the episode (not to go).
        discounted = np.empty_like(data.rewards)
        running = 0.0
        for t, reward in enumerate(data.rewards):
            running = reward if t == 0 or data.episode[t] != data.episode[t - 1] else running * gamma + reward
            discounted[t] = running
        venv.ret_rms.mean, venv.ret_rms.var, venv.ret_rms.count = (float(discounted.mean()),
                                                                   float(discounted.var()), float(len(discounted)))


class ClonedActor:
    """The model's deterministic policy on raw observations, normalised with ``venv``'s (frozen) statistics."""

    def __init__(self, model, venv) -> None:
        self.model, self.venv = model, venv

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = self.venv.normalize_obs(observation) if isinstance(self.venv, VecNormalize) else observation
        return self.model.predict(np.asarray(obs, dtype=np.float32), deterministic=True)


def _heads(policy, obs: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """SB3's policy mean and value for normalised observations."""
    latent_pi, latent_vf = policy.mlp_extractor(policy.extract_features(obs, policy.features_extractor))
    return policy.action_net(latent_pi), policy.value_net(latent_vf).squeeze(-1)


def _tensors(model, venv, data: Rollouts, gamma: float):
    obs = venv.normalize_obs(data.obs) if isinstance(venv, VecNormalize) else data.obs
    returns = data.returns_to_go(gamma)
    if isinstance(venv, VecNormalize) and venv.norm_reward:  # the critic learns the returns PPO will see
        returns = returns / np.sqrt(venv.ret_rms.var + venv.epsilon)
    device = model.device
    return (torch.as_tensor(obs, dtype=torch.float32, device=device),
            torch.as_tensor(data.labels, dtype=torch.float32, device=device),
            torch.as_tensor(returns, dtype=torch.float32, device=device))


def losses(model, venv, data: Rollouts, gamma: float) -> dict[str, float]:
    """Mean squared error of the policy mean against the rule's actions, and of the value against the returns."""
    obs, labels, returns = _tensors(model, venv, data, gamma)
    with torch.no_grad():
        mean, value = _heads(model.policy, obs)
    return {"action_mse": float(((mean - labels) ** 2).mean()), "value_mse": float(((value - returns) ** 2).mean())}


def clone(model, venv, data: Rollouts, config: dict, gamma: float, seed: int) -> None:
    """Fit the policy mean (and the value, if ``config['value']``) to ``data`` by minibatch Adam."""
    obs, labels, returns = _tensors(model, venv, data, gamma)
    policy = model.policy
    parameters = [p for name, p in policy.named_parameters() if name != "log_std"]
    optimiser = torch.optim.Adam(parameters, lr=float(config["learning_rate"]))
    generator = torch.Generator().manual_seed(seed)
    batch = int(config["batch_size"])
    policy.set_training_mode(True)
    for _ in range(int(config["epochs"])):
        order = torch.randperm(len(obs), generator=generator)
        for start in range(0, len(obs), batch):
            index = order[start:start + batch]
            mean, value = _heads(policy, obs[index])
            loss = ((mean - labels[index]) ** 2).sum(-1).mean()
            if config["value"]:
                loss = loss + ((value - returns[index]) ** 2).mean()
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
    policy.set_training_mode(False)


def _split(data: Rollouts, holdout: float) -> tuple[Rollouts, Rollouts | None]:
    n_episodes = len(data.successes)
    n_held = int(round(holdout * n_episodes))
    if n_held == 0 or n_held == n_episodes:
        return data, None
    keep = data.episode < n_episodes - n_held

    def part(mask, first, last):
        return Rollouts(data.obs[mask], data.labels[mask], data.rewards[mask], data.episode[mask] - first,
                        data.successes[first:last])

    return part(keep, 0, n_episodes - n_held), part(~keep, n_episodes - n_held, n_episodes)


def pretrain(model, venv, env_id: str, env_kwargs: dict, entry: dict | None, seed: int,
             out: Path | None = None) -> dict:
    """Clone ``rule`` into ``model`` (module docstring); returns (and writes to ``out/warm_start.json``) the log."""
    config = settings(entry)
    gamma = float(model.gamma)
    first = DEMO_SEED + SEED_STRIDE * seed
    demos = rollouts(env_id, env_kwargs, config["rule"], range(first, first + int(config["episodes"])))
    if isinstance(venv, VecNormalize):
        set_statistics(venv, demos, gamma)
    train_data, held_out = _split(demos, float(config["holdout"]))
    check_seeds = range(first + CHECK_OFFSET, first + CHECK_OFFSET + int(config["check_episodes"]))
    log = {"settings": config, "demo_transitions": len(demos.obs), "rule_success": float(np.mean(demos.successes)),
           "before": losses(model, venv, train_data, gamma), "rounds": []}
    if held_out is not None:
        log["before_held_out"] = losses(model, venv, held_out, gamma)
    best = None  # (score, round, policy weights) of the best clone so far
    for round_index in range(int(config["dagger_rounds"]) + 1):
        if round_index:
            dagger_first = first + DAGGER_OFFSET + (round_index - 1) * int(config["dagger_episodes"])
            train_data = train_data + rollouts(env_id, env_kwargs, config["rule"],
                                               range(dagger_first, dagger_first + int(config["dagger_episodes"])),
                                               actor=ClonedActor(model, venv))
        clone(model, venv, train_data, config, gamma, seed + round_index)
        entry_log = {"round": round_index, "transitions": len(train_data.obs),
                     "train": losses(model, venv, train_data, gamma)}
        if held_out is not None:
            entry_log["held_out"] = losses(model, venv, held_out, gamma)
        if config["check_episodes"]:
            check = rollouts(env_id, env_kwargs, config["rule"], check_seeds, actor=ClonedActor(model, venv))
            entry_log["cloned_success"] = float(np.mean(check.successes))
        log["rounds"].append(entry_log)
        score = (entry_log.get("cloned_success", 0.0), -entry_log.get("held_out", entry_log["train"])["action_mse"])
        if best is None or score > best[0]:
            best = (score, round_index, copy.deepcopy(model.policy.state_dict()))
    model.policy.load_state_dict(best[2])
    log["kept_round"] = best[1]
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "warm_start.json").write_text(json.dumps(log, indent=2))
    return log

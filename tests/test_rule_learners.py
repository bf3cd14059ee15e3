"""The learners that use the rules: residual PPO (agents.residual), PPO warm-started by cloning (agents.warm_start)."""

import json

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import VecNormalize

import biped_envs  # noqa: F401
import rule_baselines
from agents import residual, warm_start
from agents.config import hyperparams_for, load_all
from agents.evaluate import evaluate
from agents.policies import parse_policy
from agents.train import train
from biped_envs.evaluation import run_episode

ENV = "biped_envs/CompassGaitWalk-v0"
MUJOCO_ENV = "biped_envs/FootedWalkerWalk-v0"  # its thesis rule remembers the last heel strike (SB3 state)
TINY = {"n_steps": 64, "batch_size": 64, "n_epochs": 1, "n_envs": 2}


def rule_episode(env_id: str, seed: int):
    """Actions and return of the thesis rule's episode, driven as biped_envs.evaluation does."""
    env = gym.make(env_id)
    policy = rule_baselines.make("thesis", env)
    obs, _ = env.reset(seed=seed)
    state, start, actions, total = None, np.array([True]), [], 0.0
    while True:
        action, state = policy.predict(obs, state=state, episode_start=start)
        start = np.array([False])
        actions.append(action)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward
        if terminated or truncated:
            return np.array(actions), total


@pytest.mark.parametrize("env_id", [ENV, MUJOCO_ENV])
def test_zero_correction_replays_the_rule_exactly(env_id):
    expected_actions, expected_return = rule_episode(env_id, seed=3)
    env = residual.ResidualRuleWrapper(gym.make(env_id), "thesis", scale=0.5)
    obs, _ = env.reset(seed=3)
    actions, total = [], 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        actions.append(info["applied_action"])
        total += reward
        if terminated or truncated:
            break
    np.testing.assert_array_equal(np.array(actions), expected_actions)
    assert total == expected_return
    assert len(actions) == 1000  # the rule walks the whole episode
    assert env.observation_space.shape == (gym.make(env_id).observation_space.shape[0] + 3,)


def test_correction_is_scaled_clipped_and_added_to_the_rule():
    rule_action = np.array([0.5, -0.9, 0.0], dtype=np.float32)
    # 0.5 + 0.5·1 = 1; -0.9 + 0.5·(-1) = -1.4 → -1; the correction 2 is clipped to 1 first: 0 + 0.5·1.
    np.testing.assert_allclose(residual.corrected(rule_action, np.array([1.0, -1.0, 2.0]), 0.5), [1.0, -1.0, 0.5])
    assert residual.corrected(rule_action, np.array([1.0, -1.0, 2.0]), 0.5).dtype == np.float32


def test_residual_policy_with_zero_correction_is_the_rule_with_its_memory():
    """ResidualPolicy threads the rule's state through SB3's predict as biped_envs.evaluation runs it."""

    class ZeroCorrection:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            assert observation.shape[-1] == 11  # the walker's 8 observations and the rule's 3 actions
            return np.zeros(3, dtype=np.float32), None

    env = gym.make(MUJOCO_ENV)
    expected = run_episode(env, rule_baselines.make("thesis", env), seed=4)
    ours = run_episode(env, residual.ResidualPolicy.for_env(env, ZeroCorrection(), {"scale": 1.0}), seed=4)
    assert (ours.steps_taken, ours.distance, ours.positive_work) == \
        (expected.steps_taken, expected.distance, expected.positive_work)


def test_start_at_rule_makes_the_deterministic_correction_zero():
    venv = make_vec_env(ENV, n_envs=1, seed=0, wrapper_class=residual.ResidualRuleWrapper)
    model = PPO("MlpPolicy", venv, seed=0, policy_kwargs={"log_std_init": -2.5})
    residual.start_at_rule(model)
    obs = np.random.default_rng(0).normal(size=(16, 11)).astype(np.float32)
    actions, _ = model.predict(obs, deterministic=True)
    np.testing.assert_array_equal(actions, np.zeros((16, 3)))


def test_settings_are_validated(tmp_path):
    with pytest.raises(ValueError, match="scale"):
        residual.settings({"scale": 0.0})
    with pytest.raises(ValueError, match="rule"):
        residual.settings({"rule": "nope"})
    with pytest.raises(ValueError, match="residual settings"):
        residual.settings({"gain": 1.0})
    with pytest.raises(ValueError, match="episodes"):
        warm_start.settings({"episodes": 0})
    with pytest.raises(ValueError, match="holdout"):
        warm_start.settings({"holdout": 1.0})
    with pytest.raises(ValueError, match="batched"):
        train(ENV, algo="residual_ppo", timesteps=64, vec="batched", out=tmp_path,
              hyperparams={**hyperparams_for(ENV, "residual_ppo"), **TINY})


@pytest.mark.parametrize("algo", ["residual_ppo", "bc_ppo"])
def test_hyperparameters_cover_every_registered_env(algo):
    entries = load_all(algo)
    ours = [env_id for env_id in gym.registry if env_id.startswith("biped_envs/")]
    assert ours and not [env_id for env_id in ours if env_id not in entries]


def test_returns_to_go_restart_at_each_episode():
    data = warm_start.Rollouts(np.zeros((5, 1)), np.zeros((5, 1)), np.array([1.0, 2.0, 3.0, 4.0, 5.0]),
                               np.array([0, 0, 0, 1, 1]), [True, False])
    # gamma 0.5: 1 + 0.5·2 + 0.25·3 = 2.75, 2 + 0.5·3 = 3.5, 3; then 4 + 0.5·5 = 6.5, 5.
    np.testing.assert_allclose(data.returns_to_go(0.5), [2.75, 3.5, 3.0, 6.5, 5.0])


def test_cloning_fits_the_rule_on_held_out_states(tmp_path):
    torch.manual_seed(0)
    venv = VecNormalize(make_vec_env(ENV, n_envs=1, seed=0))
    model = PPO("MlpPolicy", venv, seed=0, policy_kwargs={"log_std_init": -2.5})
    log = warm_start.pretrain(model, venv, ENV, {}, {"episodes": 5, "epochs": 15, "holdout": 0.2, "check_episodes": 0},
                              seed=0, out=tmp_path)
    assert json.loads((tmp_path / "warm_start.json").read_text())["demo_transitions"] == 5000
    before, after = log["before_held_out"]["action_mse"], log["rounds"][0]["held_out"]["action_mse"]
    assert after < 0.05 * before
    # The statistics the clone was fitted with are the demonstrations' (VecNormalize's definition).
    held_out = warm_start.rollouts(ENV, {}, "thesis", [warm_start.DEMO_SEED + 4])
    actions, _ = warm_start.ClonedActor(model, venv).predict(held_out.obs)
    assert np.mean(np.abs(actions - held_out.labels)) < 0.03


def test_dagger_rollouts_follow_the_learner_and_are_labelled_by_the_rule():
    class Zero:
        def predict(self, observation, state=None, episode_start=None, deterministic=True):
            return np.zeros(3, dtype=np.float32), None

    data = warm_start.rollouts(ENV, {}, "thesis", [7], actor=Zero())
    env = gym.make(ENV)
    rule = rule_baselines.make("thesis", env)  # memoryless on the analytic walker: a label is a function of obs
    obs, _ = env.reset(seed=7)
    for t in range(len(data.obs)):
        np.testing.assert_array_equal(data.obs[t], obs)
        np.testing.assert_array_equal(data.labels[t], rule.predict(obs)[0])
        obs, reward, terminated, truncated, _ = env.step(np.zeros(3, dtype=np.float32))
        assert data.rewards[t] == reward
    assert terminated or truncated


def test_pretrain_keeps_the_best_dagger_round():
    venv = VecNormalize(make_vec_env(ENV, n_envs=1, seed=0))
    model = PPO("MlpPolicy", venv, seed=0, policy_kwargs={"log_std_init": -2.5})
    log = warm_start.pretrain(model, venv, ENV, {}, {"episodes": 2, "holdout": 0.5, "epochs": 2, "dagger_rounds": 1,
                                                     "dagger_episodes": 1, "check_episodes": 1}, seed=0)
    rounds = log["rounds"]
    assert [r["round"] for r in rounds] == [0, 1] and rounds[0]["transitions"] < rounds[1]["transitions"]
    scores = [(r["cloned_success"], -r["held_out"]["action_mse"]) for r in rounds]
    assert log["kept_round"] == scores.index(max(scores))
    held_out = warm_start.rollouts(ENV, {}, "thesis", [warm_start.DEMO_SEED + 1])  # the second demonstration
    assert warm_start.losses(model, venv, held_out, model.gamma)["action_mse"] == \
        pytest.approx(rounds[log["kept_round"]]["held_out"]["action_mse"], rel=1e-6)


@pytest.fixture(scope="module")
def tiny_runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("learners")
    runs = {}
    for algo, extra in (("residual_ppo", {}),
                        ("bc_ppo", {"warm_start": {"episodes": 2, "epochs": 1, "check_episodes": 1}})):
        runs[algo] = train(ENV, algo=algo, timesteps=128, seed=0, out=root / algo, eval_freq=128, eval_episodes=1,
                           checkpoint_freq=128, hyperparams={**hyperparams_for(ENV, algo), **TINY, **extra})
    return runs


def test_tiny_runs_write_run_folders_that_evaluate_loads(tiny_runs, tmp_path):
    assert (tiny_runs["bc_ppo"] / "warm_start.json").exists()
    for run in tiny_runs.values():
        assert (run / "model.zip").exists() and (run / "vecnormalize.npz").exists()
    out = evaluate(ENV, ["rule:thesis", f"residual_ppo:{tiny_runs['residual_ppo']}", f"bc_ppo:{tiny_runs['bc_ppo']}",
                         f"bc_ppo:{tiny_runs['bc_ppo']}/cloned_model.zip"], episodes=1, out=tmp_path, video=False)
    report = (out / "report.md").read_text()
    assert "residual_ppo:" in report and "bc_ppo:" in report and "cloned_model.zip" in report


def test_a_residual_run_resumes_on_its_wrapped_env(tiny_runs):
    train(ENV, timesteps=256, out=tiny_runs["residual_ppo"], resume=True, eval_freq=128, eval_episodes=1,
          checkpoint_freq=128)
    assert (tiny_runs["residual_ppo"] / "checkpoints" / "step_256.json").exists()


def test_a_residual_run_needs_its_own_prefix(tiny_runs):
    with pytest.raises(ValueError, match="trained as residual_ppo"):
        parse_policy(f"ppo:{tiny_runs['residual_ppo']}")
    with pytest.raises(ValueError, match="trained as bc_ppo"):
        parse_policy(f"residual_ppo:{tiny_runs['bc_ppo']}")

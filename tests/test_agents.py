"""Training, resuming and evaluating: fast versions of what train.py and agents.evaluate do."""

import gymnasium as gym
import numpy as np
import pytest
import yaml

import biped_envs  # noqa: F401
from agents.config import hyperparams_for, load_all
from agents.evaluate import evaluate
from agents.policies import load_ppo, parse_policy
from agents.runfolder import checkpoint_steps, normalized
from agents.train import train

ENV = "biped_envs/CompassGaitWalk-v0"
TINY = {"n_steps": 64, "batch_size": 64, "n_epochs": 1}


def tiny_hyperparams():
    params = hyperparams_for(ENV)
    params.update(TINY)
    params["n_envs"] = 2
    return params


def test_hyperparameters_cover_every_registered_env():
    entries = load_all("ppo")
    ours = [env_id for env_id in gym.registry if env_id.startswith("biped_envs/")]
    assert ours and not [env_id for env_id in ours if env_id not in entries]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs") / "walk"
    train(ENV, timesteps=256, seed=0, out=out, eval_freq=128, eval_episodes=1, checkpoint_freq=128,
          hyperparams=tiny_hyperparams())
    return out


def test_training_writes_a_complete_run_folder(tiny_run):
    for name in ("config.yml", "model.zip", "vecnormalize.npz", "best_model.zip", "best_vecnormalize.npz",
                 "wallclock.csv", "eval/evaluations.npz", "checkpoints/step_256.json", "monitor/0.monitor.csv"):
        assert (tiny_run / name).exists(), name
    assert list((tiny_run / "tb").iterdir())
    config = yaml.safe_load((tiny_run / "config.yml").read_text())
    assert config["env_id"] == ENV and config["timesteps"] == 256
    assert not list(tiny_run.rglob("*.tmp"))  # atomic writes leave no partial files


def test_resume_continues_from_the_checkpoint_and_keeps_the_logs(tiny_run):
    monitor_before = (tiny_run / "monitor" / "0.monitor.csv").read_text()
    train(ENV, timesteps=512, out=tiny_run, resume=True, eval_freq=128, eval_episodes=1, checkpoint_freq=128)
    assert max(checkpoint_steps(tiny_run / "checkpoints")) == 512
    assert (tiny_run / "monitor" / "0.monitor.csv").read_text().startswith(monitor_before)
    clock = np.loadtxt(tiny_run / "wallclock.csv", delimiter=",", skiprows=1, ndmin=2)
    assert clock[-1, 0] == 512 and np.all(np.diff(clock[:, 1]) >= 0)
    assert len(list((tiny_run / "tb").iterdir())) == 1  # the same TensorBoard run goes on


def test_saved_policy_predicts_valid_actions(tiny_run):
    env = gym.make(ENV)
    obs, _ = env.reset(seed=0)
    action, _ = load_ppo(tiny_run).predict(obs)
    assert env.action_space.contains(action)


def test_saved_policy_acts_as_sb3_with_its_frozen_vecnormalize(tiny_run):
    """PPOPolicy applies the statistics itself; SB3's VecNormalize (training off) holding them must agree."""
    from stable_baselines3.common.vec_env import DummyVecEnv

    policy = load_ppo(tiny_run)
    venv = normalized(DummyVecEnv([lambda: gym.make(ENV)]), policy.stats, training=False)
    model = policy.model
    raw = venv.reset()
    for _ in range(20):
        ours, _ = policy.predict(venv.get_original_obs())
        theirs, _ = model.predict(raw, deterministic=True)
        np.testing.assert_array_equal(ours, theirs[0] if ours.ndim == 1 else theirs)
        raw, _, _, _ = venv.step(theirs)


def test_evaluation_runs_rules_and_ppo_and_writes_every_output(tiny_run, tmp_path):
    out = evaluate("biped_envs/CompassGaitRecover-v0", ["rule:thesis", f"ppo:{tiny_run}"], episodes=2,
                   out=tmp_path, push_forces=[0.0, 40.0], push_episodes=1, transfer=True)
    for name in ("report.md", "episodes.csv", "summary.csv", "success_vs_push.csv", "time_to_rule_success.csv",
                 "learning_curves.png", "success_vs_push.png", "phase_portraits.png", "zmp_traces.png",
                 "rule_thesis-episode-0.mp4"):
        assert (out / name).exists() and (out / name).stat().st_size > 0, name
    assert len(list(out.glob("*.mp4"))) == 2
    report = (out / "report.md").read_text()
    assert "rule:thesis" in report and "ppo:" in report


def test_policy_specs_are_validated():
    with pytest.raises(ValueError, match="rule"):
        parse_policy("rule:nope")
    with pytest.raises(ValueError, match="run folder or a .zip"):
        parse_policy("ppo:/nonexistent/run")
    with pytest.raises(ValueError, match="no model"):
        parse_policy("ppo:/nonexistent/model.zip")
    with pytest.raises(ValueError, match="policy"):
        parse_policy("sac:x")


def test_bad_training_arguments_raise_value_error(tmp_path):
    with pytest.raises(ValueError, match="timesteps"):
        train(ENV, timesteps=0, out=tmp_path / "a")
    with pytest.raises(ValueError, match="n_envs"):
        train(ENV, timesteps=10, n_envs=0, out=tmp_path / "b")
    with pytest.raises(ValueError, match="unknown env"):
        train("biped_envs/Nope-v0", timesteps=10, out=tmp_path / "c")
    with pytest.raises(ValueError, match="env_kwargs: .*nope"):
        train(ENV, timesteps=10, env_kwargs={"nope": 1}, out=tmp_path / "d")
    with pytest.raises(ValueError, match="seed must be an integer >= 0"):
        train(ENV, timesteps=10, seed="0", out=tmp_path / "e")
    with pytest.raises(ValueError, match="n_steps"):  # refused by PPO itself, once the envs are built
        train(ENV, timesteps=10, hyperparams={**tiny_hyperparams(), "n_steps": 0}, out=tmp_path / "f")
    assert not [p.name for p in tmp_path.glob("*/*") if p.name != ".lock"]  # no half-made run folder


def _curve(success):
    return {"timesteps": np.arange(1, len(success) + 1) * 1000, "success": np.asarray(success, dtype=float),
            "seconds": np.full(len(success), np.nan)}


def test_a_learning_curve_has_plateaued_by_the_training_stop_criterion():
    from agents.evaluate import has_plateaued

    # 3-evaluation means: 0.3 at the 3rd evaluation, then 0.3 ... 0.333 for 10 more: no gain beyond 0.05.
    assert has_plateaued(_curve([0.3] * 4 + [0.35, 0.3, 0.3, 0.35] + [0.3] * 5))
    assert not has_plateaued(_curve([0.3] * 4 + [0.35, 0.3, 0.3, 0.5] + [0.3] * 5))  # a mean of 0.367
    assert has_plateaued(_curve([0.0] * 13))  # flat at zero for 11 means is a plateau too
    assert not has_plateaued(_curve([0.0] * 12))  # 10 means: nothing before the patience of 10 to compare
    assert not has_plateaued(_curve([0.0] * 12 + [0.2]))  # the last mean 0.067 beats 0.0 by more than 0.05
    assert has_plateaued(_curve([0.0] * 12 + [0.15]))  # 0.05 exactly: within
    assert has_plateaued(_curve([0.0, 1.0, 1.0, 1.0]))  # perfect success: nothing left to gain
    assert not has_plateaued(_curve([np.nan] * 13))  # no success logged

"""The batched MuJoCo walkers (``gym.make_vec(id, num_envs=n)``): bit for bit ``SyncVectorEnv`` of ``gym.make`` envs
in both autoreset modes, Gymnasium's vector checks, and PPO through the SB3 adapter as through ``DummyVecEnv``."""

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.vector import AutoresetMode, SyncVectorEnv
from stable_baselines3 import PPO

import biped_envs  # noqa: F401  (registers the envs)
from agents.train import build_vec_env
from agents.vec_env import SB3VecEnvAdapter
from biped_envs.envs.mujoco_ids import MUJOCO_ENVS, versioned_id
from biped_envs.mujoco_vector import MujocoWalkerVectorEnv

MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]


def _assert_same(ours, reference, where: str) -> None:
    """Equal keys, dtypes and values, bit for bit (NaN equal to NaN), dicts and object arrays entry by entry."""
    assert data_equivalence(ours, reference, exact=True), where


# (ID, kwargs, action scale): falls and truncations, pushes and full stops, every walker.
@pytest.mark.parametrize("mode", MODES, ids=[m.value for m in MODES])
@pytest.mark.parametrize("env_id, kwargs, scale", [
    ("biped_envs/FootedWalkerStart-v1", {"max_episode_steps": 40}, 1.0),
    ("biped_envs/CompassWalkerWalk-v1", {"max_episode_steps": 30}, 0.3),
    ("biped_envs/KneeWalkerRecover-v1", {"push_interval": 0.2, "stop_probability": 0.5, "max_episode_steps": 50},
     0.3),
    ("biped_envs/TorsoWalkerWalk-v0", {"max_episode_steps": 40}, 0.5),
])
def test_the_batch_follows_sync_vector_env_in_each_autoreset_mode(mode, env_id, kwargs, scale):
    num_envs, seed = 3, 7
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the -v0 ID
        ours = gym.make_vec(env_id, num_envs=num_envs, autoreset_mode=mode, **kwargs)
        reference = SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)], autoreset_mode=mode)
    assert isinstance(ours, MujocoWalkerVectorEnv) and ours.metadata["autoreset_mode"] == mode
    _assert_same(ours.reset(seed=seed), reference.reset(seed=seed), "reset")
    rng = np.random.default_rng(1)
    ends = 0
    for t in range(120):
        actions = (scale * rng.uniform(-1, 1, ours.action_space.shape)).astype(np.float32)
        step, ref_step = ours.step(actions), reference.step(actions)
        _assert_same(step, ref_step, f"step {t}")
        ends += int((step[2] | step[3]).sum())
    assert ends >= 3
    _assert_same(ours.reset(seed=[3, None, 5]), reference.reset(seed=[3, None, 5]), "reset with a list")
    mask = np.array([False, True, False])
    _assert_same(ours.reset(options={"reset_mask": mask}), reference.reset(options={"reset_mask": mask.copy()}),
                 "reset_mask")
    ours.close()
    reference.close()


def test_every_mujoco_id_in_every_version_makes_the_batch_with_its_time_limit():
    for env_id in MUJOCO_ENVS:
        spec = gym.spec(versioned_id(env_id, 1))
        assert spec.vector_entry_point == "biped_envs.mujoco_vector:MujocoWalkerVectorEnv"
    envs = gym.make_vec("biped_envs/KneeWalkerWalk-v1", num_envs=2)
    assert isinstance(envs, MujocoWalkerVectorEnv) and envs.max_episode_steps == 1000
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert envs.observation_space.shape == (2, 12) and envs.action_space.shape == (2, 5)


def test_the_batch_keeps_gymnasiums_vector_contract():
    envs = gym.make_vec("biped_envs/FootedWalkerWalk-v1", num_envs=2, max_episode_steps=5)
    envs.reset(seed=0)
    envs.action_space.seed(0)
    kept = []
    for _ in range(8):
        step = envs.step(envs.action_space.sample())
        assert envs.observation_space.contains(step[0])
        assert step[1].dtype == np.float64 and step[2].dtype == step[3].dtype == np.bool_
        kept.append((step[0].copy(), step[0], step[4]["x_position"].copy(), step[4]["x_position"]))
    for copy, returned, x_copy, x_returned in kept:  # later steps never overwrite what a step returned
        assert np.array_equal(copy, returned) and np.array_equal(x_copy, x_returned)
    next_step = gym.wrappers.vector.NormalizeObservation(
        gym.make_vec("biped_envs/FootedWalkerWalk-v1", num_envs=2, autoreset_mode="NextStep"))
    next_step.reset(seed=0)
    assert np.isfinite(next_step.step(np.zeros((2, 3), dtype=np.float32))[0]).all()


def test_a_pickled_batch_steps_on_as_the_original():
    envs = gym.make_vec("biped_envs/KneeWalkerWalk-v1", num_envs=2)
    envs.reset(seed=0)
    actions = np.full((2, 5), 0.2, dtype=np.float32)
    envs.step(actions)
    copy = pickle.loads(pickle.dumps(envs))
    _assert_same(copy.step(actions), envs.step(actions), "the copy's step")


def test_bad_arguments_raise_a_value_error_naming_them():
    with pytest.raises(ValueError, match="autoreset_mode must be one of"):
        MujocoWalkerVectorEnv(num_envs=2, autoreset_mode="sometimes")
    with pytest.raises(ValueError, match="num_envs"):
        MujocoWalkerVectorEnv(num_envs=0)
    with pytest.raises(ValueError, match="render_mode"):
        MujocoWalkerVectorEnv(num_envs=1, render_mode="rgb_array")
    envs = MujocoWalkerVectorEnv(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        envs.step(np.zeros((2, 3)))
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="num_envs=2 rows"):
        envs.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="reset_mask"):
        envs.reset(options={"reset_mask": np.zeros(2, dtype=bool)})


def test_init_state_of_one_row_per_env_starts_each_env_at_its_row():
    states = np.array([[0.2, -0.2, -1.0, -0.8], [0.15, -0.15, -0.9, -0.6]])
    envs = gym.make_vec("biped_envs/FootedWalkerWalk-v1", num_envs=2)
    obs, infos = envs.reset(seed=0, options={"init_state": states})
    for i, state in enumerate(states):
        single_obs, single_info = gym.make("biped_envs/FootedWalkerWalk-v1").reset(seed=i,
                                                                                   options={"init_state": state})
        assert np.array_equal(obs[i], single_obs)
        assert np.array_equal(infos["post_impact_state"][i], single_info["post_impact_state"])
    with pytest.raises(ValueError, match=r"one per env \(2, 4\)"):
        envs.reset(options={"init_state": states[:1]})


def _trained_parameters(venv) -> list[torch.Tensor]:
    model = PPO("MlpPolicy", venv, seed=0, n_steps=32, batch_size=32, n_epochs=2, device="cpu",
                policy_kwargs={"net_arch": [16]})
    model.learn(3 * 32 * venv.num_envs)
    episodes = [(info["r"], info["l"]) for info in model.ep_info_buffer]
    return [p.detach().clone() for p in model.policy.parameters()], episodes


def test_ppo_through_the_batch_learns_what_it_learns_through_dummy_vec_env(tmp_path):
    """agents.train's two training envs, vec="batched" and vec="dummy": the same episodes, the same weights."""
    env_id, n_envs, kwargs = "biped_envs/FootedWalkerStart-v1", 2, {"max_episode_steps": 40}
    torch.set_num_threads(1)
    ours, our_episodes = _trained_parameters(build_vec_env(env_id, n_envs, 0, kwargs, tmp_path / "b", "batched"))
    theirs, their_episodes = _trained_parameters(build_vec_env(env_id, n_envs, 0, kwargs, tmp_path / "d", "dummy"))
    assert len(our_episodes) >= 3 and [n for _, n in our_episodes] == [n for _, n in their_episodes]
    # Monitor rounds a return to 6 decimals, VecMonitor keeps it in float32.
    assert np.allclose([r for r, _ in our_episodes], [r for r, _ in their_episodes], rtol=0, atol=1e-6)
    assert all(torch.equal(a, b) for a, b in zip(ours, theirs, strict=True))


def test_the_sb3_adapter_reaches_each_mujoco_env_of_the_batch():
    venv = SB3VecEnvAdapter(gym.make_vec("biped_envs/FootedWalkerWalk-v1", num_envs=3, friction=0.6))
    venv.reset()
    assert venv.get_attr("walker_kind") == ["footed"] * 3
    venv.set_attr("marker", 5, indices=[1])
    assert [getattr(env, "marker", None) for env in venv.env.envs] == [None, 5, None]
    summaries = venv.env_method("episode_summary", indices=[0, 2])
    assert len(summaries) == 2 and all(summary.steps_taken == 0 for summary in summaries)

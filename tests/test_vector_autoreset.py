"""The batched env's two autoreset modes (``gym.make_vec(id, num_envs=n, autoreset_mode=...)``) against
Gymnasium's ``SyncVectorEnv`` of ``gym.make`` envs in the same mode, bit for bit, and Gymnasium's vector wrappers
that need next-step autoreset."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs.vector import CompassGaitVectorEnv
from test_vector import _actions, _assert_infos_agree

MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP]


# (env, kwargs, torque scale of the random half): falls, truncations, pushes, full stops and (leg_com 0.999 under
# full torques) divergence, each in both modes.
@pytest.mark.parametrize("mode", MODES, ids=[m.value for m in MODES])
@pytest.mark.parametrize("env_id, kwargs, scale", [
    ("biped_envs/CompassGaitWalk-v0", {"max_episode_steps": 60}, 1.0),
    ("biped_envs/CompassGaitRecover-v0", {"push_interval": 0.3, "stop_probability": 0.3, "max_episode_steps": 90},
     0.2),
    ("biped_envs/CompassGaitWalk-v0", {"leg_com": 0.999, "max_episode_steps": 60}, 1.0),
])
def test_the_batch_follows_sync_vector_env_in_each_autoreset_mode(mode, env_id, kwargs, scale):
    num_envs, seed = 6, 3
    ours = gym.make_vec(env_id, num_envs=num_envs, autoreset_mode=mode, **kwargs)
    assert isinstance(ours, CompassGaitVectorEnv) and ours.metadata["autoreset_mode"] == mode
    reference = SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)], autoreset_mode=mode)
    obs, infos = ours.reset(seed=seed)
    ref_obs, ref_infos = reference.reset(seed=seed)
    assert np.array_equal(obs, ref_obs)
    _assert_infos_agree(infos, ref_infos, "reset")
    rng = np.random.default_rng(1)
    ends = diverged = 0
    for t in range(200):
        actions = _actions(rng, num_envs, scale)
        step, ref_step = ours.step(actions), reference.step(actions)
        assert np.array_equal(step[0], ref_step[0]), f"obs at step {t}"
        assert np.array_equal(step[1], ref_step[1]), f"reward at step {t}"
        assert np.array_equal(step[2], ref_step[2]) and np.array_equal(step[3], ref_step[3]), f"ends at step {t}"
        _assert_infos_agree(step[4], ref_step[4], f"step {t}")
        ends += int((step[2] | step[3]).sum())
        reasons = step[4]["final_info"]["fall_reason"] if mode == AutoresetMode.SAME_STEP and "final_info" in \
            step[4] else step[4]["fall_reason"][step[2]]
        diverged += int(np.sum(reasons == "diverged"))
    assert ends >= 6
    if kwargs.get("leg_com") == 0.999:
        assert diverged >= 1


def test_in_next_step_mode_an_ended_env_restarts_on_the_following_step():
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=2, autoreset_mode="NextStep",
                        max_episode_steps=3)
    envs.reset(seed=0)
    for _ in range(3):
        obs, rewards, terminated, truncated, infos = envs.step(np.zeros((2, 3), dtype=np.float32))
    assert truncated.all() and "final_obs" not in infos
    single = gym.make("biped_envs/CompassGaitWalk-v0")
    single.reset(seed=0)
    start, _ = single.reset()  # the env's generator goes on, as the batch's env 0's does
    obs, rewards, terminated, truncated, infos = envs.step(np.ones((2, 3), dtype=np.float32))
    # Gymnasium's next-step contract: the reset observation, reward 0, neither end, the reset info.
    assert np.array_equal(obs[0], start) and np.array_equal(rewards, [0.0, 0.0])
    assert not terminated.any() and not truncated.any() and "reward_speed" not in infos


def test_gymnasiums_next_step_wrappers_take_the_batch():
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=4, autoreset_mode=AutoresetMode.NEXT_STEP)
    envs = gym.wrappers.vector.NormalizeObservation(envs)
    envs.reset(seed=0)
    for _ in range(5):
        obs, *_ = envs.step(np.zeros((4, 3), dtype=np.float32))
    assert obs.shape == (4, 8) and np.isfinite(obs).all()
    with pytest.raises(ValueError, match="autoreset_mode must be one of"):
        gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=2, autoreset_mode="sometimes")

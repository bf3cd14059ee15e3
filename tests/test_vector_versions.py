"""The batched analytic walkers of the -v1 IDs (biped_envs.vector): bit for bit gym.make's, and the kernels' rewards
and success the task methods', as tests/test_vector.py checks them for -v0."""

import pytest

from biped_envs.registration import ANALYTIC_VERSION_KWARGS

from test_vector import KERNEL_CASES
from test_vector import test_every_env_of_the_batch_follows_gym_make_with_seed_plus_its_index as follows_gym_make
from test_vector import test_the_kernels_rewards_and_infos_are_the_task_methods_bit_for_bit as kernels_are_methods


# (env, kwargs, torque scale of the random half, and the least heel strikes and falls the run must go through)
@pytest.mark.parametrize("env_id, kwargs, scale, min_strikes, min_falls", [
    ("biped_envs/CompassGaitPassive-v1", {"max_episode_steps": 150}, 1.0, 10, 3),
    ("biped_envs/CompassGaitWalk-v1", {"max_episode_steps": 100}, 1.0, 3, 10),
    ("biped_envs/CompassGaitStart-v1", {"max_episode_steps": 80}, 1.0, 5, 5),
    ("biped_envs/CompassGaitRecover-v1", {"push_interval": 0.3, "stop_probability": 0.3, "max_episode_steps": 150},
     0.2, 5, 1),
])
def test_every_env_of_a_v1_batch_follows_gym_make_with_seed_plus_its_index(env_id, kwargs, scale, min_strikes,
                                                                          min_falls):
    follows_gym_make(env_id, kwargs, scale, min_strikes, min_falls, 0)


@pytest.mark.parametrize("task, task_kwargs, scale, env_kwargs", KERNEL_CASES)
def test_the_kernels_v1_rewards_and_infos_are_the_task_methods_bit_for_bit(task, task_kwargs, scale, env_kwargs):
    """With -v1's walker (ANALYTIC_VERSION_KWARGS) and its rewards."""
    kernels_are_methods(task, {**task_kwargs, "reward_version": 1}, scale,
                        {**ANALYTIC_VERSION_KWARGS.get(1, {}), **env_kwargs})

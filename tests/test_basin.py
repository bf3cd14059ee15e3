"""Basins of attraction with the batched env and the kick that leaves them (biped_envs.analysis)."""

import math

import gymnasium as gym
import numpy as np
import pytest

from biped_envs import analysis
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import THESIS_PASSIVE_STATE

SLOPE = math.radians(3.0)


@pytest.fixture(scope="module")
def z_star():
    stepper = analysis.compass_gait_stepper(CompassGaitParams(slope=SLOPE))
    return analysis.find_fixed_point(stepper, analysis.state_to_section(np.array(THESIS_PASSIVE_STATE))).point


def test_the_limit_cycle_and_a_near_start_are_in_the_basin_and_a_slow_start_is_not(z_star):
    starts = np.array([z_star, z_star + [0.01, 0.02, 0.0], [z_star[0], 0.3, z_star[2]]])
    envs = gym.make_vec("biped_envs/CompassGaitPassive-v0", num_envs=3, max_episode_steps=2000)
    inside = analysis.basin_of_attraction(envs, z_star, starts, control_steps=1500)
    assert inside.tolist() == [True, True, False]  # 0.3 rad/s cannot carry the hip over the stance foot


def test_one_env_per_start_is_required(z_star):
    envs = gym.make_vec("biped_envs/CompassGaitPassive-v0", num_envs=2)
    with pytest.raises(ValueError, match="num_envs"):
        analysis.basin_of_attraction(envs, z_star, np.array([z_star]))


def test_the_falling_kick_is_a_bound_the_walker_survives_just_below(z_star):
    stepper = analysis.compass_gait_stepper(CompassGaitParams(slope=SLOPE))
    forward, backward = analysis.smallest_falling_kick(stepper, z_star, steps=10, iterations=10)
    assert 0.0 < forward < 2.0 and 0.0 < backward < 2.0
    for kick in (0.95 * forward, -0.95 * backward):
        z = z_star + np.array([0.0, kick, 0.0])
        for _ in range(10):
            z = stepper(z)
        assert np.all(np.isfinite(z))

"""The two virtual fields of the ``virtual_gravity`` rule against the thesis' printed 4° gait (ch. 4.2.1)."""

import math

import gymnasium as gym
import numpy as np
import pytest

import rule_baselines
from biped_envs import analysis
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE

PHI = math.radians(4.0)


def law(policy):
    obs = np.zeros(8)

    def inputs(state):
        obs[:4] = state
        return np.r_[policy.torques(obs), 0.0, 0.0]

    return inputs


@pytest.fixture(scope="module")
def env():
    return gym.make("biped_envs/CompassGaitWalk-v0")


def limit_cycle(env, formulation, dt=0.0005):
    policy = rule_baselines.make("virtual_gravity", env, slope=PHI, formulation=formulation)
    stepper = analysis.compass_gait_stepper(env.unwrapped.params, law(policy), dt=dt)
    return analysis.find_fixed_point(stepper, np.array([-0.3, 1.14, 0.22]), tol=1e-10)


def test_asanos_added_field_reproduces_all_four_printed_digits_of_the_4_degree_gait(env):
    fixed = limit_cycle(env, "asano")
    printed = np.array(THESIS_VIRTUAL_SLOPE_STATE)[[0, 2, 3]]
    assert fixed.stable
    assert np.round(fixed.point, 4) == pytest.approx(printed, abs=1e-12)


def test_asanos_gait_is_the_slope_gait_with_rates_scaled_by_the_root_of_the_field_magnitude(env):
    """The field g / cos φ scales time by √(cos φ): same angles, rates × 1 / √(cos φ) = 1.00122 (within the 0.5 ms
    zero-order hold of the torques)."""
    slope, asano = limit_cycle(env, "slope"), limit_cycle(env, "asano")
    assert asano.point[0] == pytest.approx(slope.point[0], abs=1e-5)
    assert asano.point[1:] == pytest.approx(slope.point[1:] / math.sqrt(math.cos(PHI)), abs=1e-5)


def test_an_unknown_formulation_is_refused(env):
    with pytest.raises(ValueError, match="formulation"):
        rule_baselines.make("virtual_gravity", env, formulation="turned")

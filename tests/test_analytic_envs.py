"""The analytic CompassGait environments: Gymnasium/SB3 conformance, the info contract, validation, tasks."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs import analysis
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import THESIS_PASSIVE_STATE, uniform_draws

ANALYTIC_IDS = [f"biped_envs/CompassGait{task}-v0" for task in ("Passive", "Walk", "Start", "Recover")]
INFO_KEYS = {"x_position", "x_velocity", "distance", "steps_taken", "heel_strike", "post_impact_state", "phase",
             "zmp", "zmp_in_support", "slip", "fallen", "fall_reason", "positive_work", "cot", "is_success"}


@pytest.mark.parametrize("env_id", ANALYTIC_IDS)
def test_gymnasium_and_sb3_env_checkers_pass(env_id):
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded observation Box is deliberate
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=False)


@pytest.mark.parametrize("env_id", ANALYTIC_IDS)
def test_reset_with_a_seed_is_reproducible(env_id):
    def rollout(seed):
        env = gym.make(env_id)
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        trace = [obs]
        for _ in range(300):
            obs, reward, terminated, truncated, _ = env.step(0.3 * env.action_space.sample())
            trace.append(np.append(obs, reward))
            if terminated or truncated:
                break
        return trace

    first, second = rollout(7), rollout(7)
    assert len(first) == len(second)
    assert all(np.array_equal(a, b) for a, b in zip(first, second))
    assert not np.array_equal(rollout(8)[0], first[0]) or env_id.endswith("Start-v0")


@pytest.mark.parametrize("env_id", ANALYTIC_IDS)
def test_every_step_carries_the_info_contract(env_id):
    env = gym.make(env_id)
    _, info = env.reset(seed=0)
    assert INFO_KEYS <= set(info)
    _, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
    assert INFO_KEYS <= set(info)
    assert {key for key in info if key.startswith("reward_")}
    assert info["phase"] in ("single", "double")
    assert np.asarray(info["post_impact_state"]).shape == (4,)


def test_passive_env_with_zero_action_is_exactly_the_passive_walker():
    env = gym.make("biped_envs/CompassGaitPassive-v0", init_state=THESIS_PASSIVE_STATE)
    env.reset(seed=0)
    stepper = analysis.compass_gait_stepper(CompassGaitParams(slope=math.radians(3)))
    z = analysis.state_to_section(np.array(THESIS_PASSIVE_STATE))
    steps = 0
    while True:
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        assert not terminated
        if info["heel_strike"]:
            # The step map restarts each step at the impact instant; the env carries on inside the control step.
            z = stepper(z)
            assert np.allclose(analysis.state_to_section(info["post_impact_state"]), z, rtol=0, atol=1e-11)
            steps += 1
        if truncated:
            break
    assert steps >= 13 and info["is_success"]


def test_passive_walker_from_the_thesis_state_walks_indefinitely():
    env = gym.make("biped_envs/CompassGaitPassive-v0", init_state=THESIS_PASSIVE_STATE,
                   max_episode_steps=6000)
    env.reset(seed=0)
    while True:
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        if terminated or truncated:
            break
    assert not terminated
    assert info["steps_taken"] >= 80
    assert info["positive_work"] == 0.0 and info["cot"] == 0.0


def test_init_state_starts_exactly_there():
    state = np.array([-0.25, 0.25, 1.0, 0.2])
    env = gym.make("biped_envs/CompassGaitWalk-v0", init_state=state)
    obs, info = env.reset(seed=3)
    assert np.array_equal(obs[:4], state)
    obs, _ = env.reset(options={"init_state": [-0.2, 0.2, 0.0, 0.0]})
    assert obs[6] == 1.0  # zero rates: standing on both feet


def test_start_task_begins_at_rest_on_both_feet():
    env = gym.make("biped_envs/CompassGaitStart-v0")
    obs, info = env.reset(seed=0)
    assert info["phase"] == "double" and obs[6] == 1.0
    assert obs[2] == 0.0 and obs[3] == 0.0
    assert obs[1] == -obs[0] and 0.18 <= obs[1] <= 0.32
    _, _, terminated, _, info = env.step(np.zeros(3, dtype=np.float32))
    assert not terminated and info["x_velocity"] == 0.0


def test_recover_task_pushes_the_hip():
    env = gym.make("biped_envs/CompassGaitRecover-v0", push_interval=0.5, push_force_range=(50.0, 50.0),
                   stop_probability=0.0)
    env.reset(seed=1)
    pushed = False
    for _ in range(400):
        before = env.unwrapped.task.push_force(env.unwrapped._time, env.unwrapped.np_random)
        env.step(np.zeros(3, dtype=np.float32))
        pushed |= abs(before) == 50.0
    assert pushed


def test_recover_task_full_stop_brings_the_walker_to_rest():
    env = gym.make("biped_envs/CompassGaitRecover-v0", init_state=THESIS_PASSIVE_STATE, slope=math.radians(3),
                   stop_probability=1.0, push_force_range=(0.0, 0.0))
    env.reset(seed=0)
    for _ in range(200):
        obs, _, _, _, info = env.step(np.zeros(3, dtype=np.float32))
        if info["heel_strike"]:
            break
    assert info["phase"] == "double" and obs[2] == 0.0 and obs[3] == 0.0


@pytest.mark.parametrize("kwargs, name", [
    ({"hip_mass": -1.0}, "hip_mass"),
    ({"leg_mass": 0.0}, "leg_mass"),
    ({"leg_com": 0.0}, "leg_com"),
    ({"leg_com": 1.0}, "leg_com"),
    ({"foot_length": 1.5}, "foot_length"),
    ({"friction": -0.1}, "friction"),
    ({"gravity": float("nan")}, "gravity"),
    ({"slope": 1.2}, "slope"),
    ({"dt": 0.0}, "dt"),
    ({"init_state": [0.1, 0.2]}, "init_state"),
    ({"target_speed": -0.5}, "target_speed"),
])
def test_bad_parameters_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        gym.make("biped_envs/CompassGaitWalk-v0", **kwargs)


def test_nan_action_raises_value_error():
    env = gym.make("biped_envs/CompassGaitWalk-v0")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(np.array([np.nan, 0.0, 0.0], dtype=np.float32))


def test_an_ankle_torque_beyond_the_foot_ends_the_episode_with_a_reason():
    env = gym.make("biped_envs/CompassGaitWalk-v0", max_ankle_torque=200.0)
    env.reset(seed=0)
    obs, _, terminated, _, info = env.step(np.array([0.0, 1.0, 0.0], dtype=np.float32))
    assert terminated and info["fallen"] and info["fall_reason"] == "zmp"
    assert np.all(np.isfinite(obs)) and not info["is_success"]


def test_extreme_torques_never_produce_a_non_finite_observation():
    env = gym.make("biped_envs/CompassGaitStart-v0", max_hip_torque=1e4, max_ankle_torque=1e4)
    rng = np.random.default_rng(0)
    for episode in range(20):
        env.reset(seed=episode)
        for _ in range(100):
            obs, _, terminated, truncated, info = env.step(rng.uniform(-1, 1, 3).astype(np.float32))
            assert np.all(np.isfinite(obs))
            if terminated:
                assert info["fall_reason"] != ""
                break


def test_rgb_array_rendering_draws_the_walker():
    env = gym.make("biped_envs/CompassGaitPassive-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (400, 600, 3) and frame.dtype == np.uint8
    assert (frame < 250).any(axis=2).mean() > 0.005  # something besides the white background
    env.close()


def test_dt_is_exposed_and_validated():
    env = gym.make("biped_envs/CompassGaitWalk-v0", dt=0.02)
    assert env.unwrapped.dt == 0.02
    assert env.metadata["render_fps"] == 50


@pytest.mark.parametrize("low, high", [(-0.05, 0.05), (0.18, 0.32), (-3.0, 1e-3)])
def test_uniform_draws_are_numpys_uniform_bit_for_bit(low, high):
    """The starts' cheaper uniform draw gives the doubles Generator.uniform gives, and leaves the generators in
    the same state (the single and the batched env must draw alike)."""
    ours, numpys = [np.random.default_rng(s) for s in range(50)], [np.random.default_rng(s) for s in range(50)]
    for size in (1, 3, 7):
        expected = np.array([g.uniform(low, high, size=size) for g in numpys])
        drawn = uniform_draws(ours, low, high, size)
        assert drawn.shape == expected.shape and np.array_equal(drawn, expected)
    assert all(a.random() == b.random() for a, b in zip(ours, numpys))

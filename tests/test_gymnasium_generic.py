"""Gymnasium's own generic env tests, pointed at every ``biped_envs/`` ID.

Adapted from Gymnasium's repository (Farama-Foundation/Gymnasium at 3f0476a8c, MIT licence):
``tests/envs/test_envs.py`` (``test_pickle_env``, ``test_env_determinism_rollout``) and
``tests/envs/test_action_dim_check.py``
(``test_mujoco_action_dimensions``, ``test_box_actions_out_of_bound``), with its ``all_testing_env_specs`` replaced
by the suite's IDs; plus the deep copy that Gymnasium's vector and wrapper utilities make of an env.
"""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import data_equivalence

import biped_envs  # noqa: F401  (registers the envs)

ALL_IDS = sorted(spec.id for spec in gym.registry.values() if spec.id.startswith("biped_envs/"))
OOB_VALUE = 100


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_pickle_env(env_id):
    env = gym.make(env_id)
    action = env.action_space.sample()

    env_reset = env.reset(seed=123)
    env_step = env.step(action)

    pickled_env = pickle.loads(pickle.dumps(env))
    pickle_reset = pickled_env.reset(seed=123)
    pickle_step = pickled_env.step(action)

    assert data_equivalence(env_reset, pickle_reset)
    assert data_equivalence(env_step, pickle_step)

    env.close()
    pickled_env.close()


SEED = 0
NUM_STEPS = 50


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_env_determinism_rollout(env_id):
    """Run a rollout with two environments and assert equality.

    This test run a rollout of NUM_STEPS steps with two environments
    initialized with the same seed and assert that:

    - observation after first reset are the same
    - same actions are sampled by the two envs
    - observations are contained in the observation space
    - obs, rew, done and info are equals between the two envs
    """
    env_1 = gym.make(env_id, disable_env_checker=True)
    env_2 = gym.make(env_id, disable_env_checker=True)

    initial_obs_1, initial_info_1 = env_1.reset(seed=SEED)
    initial_obs_2, initial_info_2 = env_2.reset(seed=SEED)
    assert data_equivalence(initial_obs_1, initial_obs_2, exact=True)

    env_1.action_space.seed(SEED)

    for time_step in range(NUM_STEPS):
        # We don't evaluate the determinism of actions
        action = env_1.action_space.sample()

        obs_1, rew_1, terminated_1, truncated_1, info_1 = env_1.step(action)
        obs_2, rew_2, terminated_2, truncated_2, info_2 = env_2.step(action)

        assert data_equivalence(obs_1, obs_2, exact=True), f"[{time_step}] obs_1={obs_1}, obs_2={obs_2}"
        assert env_1.observation_space.contains(obs_1)  # obs_2 verified by previous assertion

        assert rew_1 == rew_2, f"[{time_step}] reward 1={rew_1}, reward 2={rew_2}"
        assert terminated_1 == terminated_2, f"[{time_step}] done 1={terminated_1}, done 2={terminated_2}"
        assert truncated_1 == truncated_2, f"[{time_step}] done 1={truncated_1}, done 2={truncated_2}"
        assert data_equivalence(info_1, info_2, exact=True), f"[{time_step}] info_1={info_1}, info_2={info_2}"

        if terminated_1 or truncated_1:  # terminated_2, truncated_2 verified by previous assertion
            env_1.reset(seed=SEED)
            env_2.reset(seed=SEED)

    env_1.close()
    env_2.close()


@pytest.mark.parametrize("env_id", [i for i in ALL_IDS if "Walker" in i])
def test_a_deep_copy_of_a_mujoco_env_walks_on_its_own_data(env_id):
    """A copy's cached views of MjData are its own: it moves as the original does, and stepping it leaves the
    original where it was."""
    env = gym.make(env_id)
    env.reset(seed=0)
    twin = copy.deepcopy(env)
    actions = np.random.default_rng(0).uniform(-0.3, 0.3, (30, env.action_space.shape[0]))
    for action in actions:
        mine, theirs = env.step(action), twin.step(action)
        assert data_equivalence(mine, theirs, exact=True)
    assert mine[4]["x_position"] != 0.0
    before = env.unwrapped.data.qpos.copy()
    for action in actions:
        twin.step(action)
    assert np.array_equal(env.unwrapped.data.qpos, before)


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_action_dimensions(env_id):
    """Test that for all environments, mis-dimensioned actions, an error is raised.

    Types of mis-dimensioned actions:
     * Too few actions
     * Too many actions
     * Too few dimensions
     * Too many dimensions
     * Incorrect shape
    """
    env = gym.make(env_id)
    env.reset()

    # Too few actions
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        env.step(env.action_space.sample()[1:])

    # Too many actions
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        env.step(np.append(env.action_space.sample(), 0))

    # Too few dimensions
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        env.step(0.1)

    # Too many dimensions
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        env.step(np.expand_dims(env.action_space.sample(), 0))

    # Incorrect shape
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        env.step(np.expand_dims(env.action_space.sample(), 1))

    # Nested lists are shapes too, and a complex action is no torque (this suite's addition)
    with pytest.raises(ValueError, match="Action dimension mismatch"):
        env.step([env.action_space.sample().tolist()])
    with pytest.raises(ValueError, match="real numbers"):
        env.step(env.action_space.sample() + 1j)

    env.close()


@pytest.mark.parametrize("env_id", ALL_IDS)
def test_box_actions_out_of_bound(env_id):
    """Test out of bound actions in Box action_space.

    Environments with Box actions spaces perform clipping inside `step`.
    The expected behaviour is that an action `out-of-bound` has the same effect
    of an action with value exactly at the upper (or lower) bound.
    (This suite's addition: ``OOB_VALUE`` 1e308 too, finite however large.)
    """
    env = gym.make(env_id)
    env.reset(seed=42)

    oob_env = gym.make(env_id, disable_env_checker=True)
    oob_env.reset(seed=42)

    dtype = np.float64
    upper_bounds = env.action_space.high.astype(dtype)
    lower_bounds = env.action_space.low.astype(dtype)

    for i, (is_upper_bound, is_lower_bound) in enumerate(
        zip(env.action_space.bounded_above, env.action_space.bounded_below, strict=True)
    ):
        oob_value = OOB_VALUE if i % 2 == 0 else 1e308
        if is_upper_bound:
            obs, _, _, _, _ = env.step(upper_bounds)
            oob_action = upper_bounds.copy()
            oob_action[i] += np.asarray(oob_value, dtype=dtype)

            assert oob_action[i] > upper_bounds[i]
            oob_obs, _, _, _, _ = oob_env.step(oob_action)

            assert np.all(obs == oob_obs)

        if is_lower_bound:
            obs, _, _, _, _ = env.step(lower_bounds)
            oob_action = lower_bounds.copy()
            oob_action[i] -= np.asarray(oob_value, dtype=dtype)

            assert oob_action[i] < lower_bounds[i]
            oob_obs, _, _, _, _ = oob_env.step(oob_action)

            assert np.all(obs == oob_obs)

    env.close()


@pytest.mark.parametrize("make", [lambda: gym.make("biped_envs/CompassGaitWalk-v0"),
                                  lambda: gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=2)])
def test_a_copy_of_an_analytic_env_keeps_its_parameter_array_read_only(make):
    """numba compiles every kernel anew (minutes) for a writable parameter array: a pickled or deep-copied env's
    array stays read-only and is its parameters' own."""
    env = make()
    for twin in (pickle.loads(pickle.dumps(env)), copy.deepcopy(env)):
        array = twin.unwrapped._p
        assert not array.flags.writeable and array is twin.unwrapped.params.as_array()


def test_rl_zoo_trains_and_enjoys_with_the_readme_commands(tmp_path):
    """The README's RL Zoo commands, shortened: train with the project's hyperparameter file, then enjoy."""
    import importlib.util

    # Not importorskip: importing rl_zoo3 replaces Gymnasium's TimeLimit for the whole test session (gym_patches)
    if importlib.util.find_spec("rl_zoo3") is None:
        pytest.skip("rl_zoo3 is not installed (pip install -e '.[zoo]')")
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    common = ["--algo", "ppo", "--env", "biped_envs/CompassGaitWalk-v0", "-f", str(tmp_path)]
    train = [sys.executable, "-m", "rl_zoo3.train", *common, "--gym-packages", "biped_envs", "-conf",
             "agents/hyperparams/ppo.yml", "-n", "256", "--eval-freq", "-1",
             "--hyperparams", "n_envs:2", "n_steps:64", "batch_size:64", "n_epochs:1"]
    subprocess.run(train, cwd=root, check=True, capture_output=True, timeout=600)
    assert (tmp_path / "ppo" / "biped_envs-CompassGaitWalk-v0_1" / "biped_envs-CompassGaitWalk-v0.zip").exists()
    enjoy = [sys.executable, "-m", "rl_zoo3.enjoy", *common, "--gym-packages", "biped_envs", "--exp-id", "0", "-n",
             "50", "--no-render"]
    subprocess.run(enjoy, cwd=root, check=True, capture_output=True, timeout=600)

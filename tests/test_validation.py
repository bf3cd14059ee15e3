"""Bad input to every env: kwargs (types, ranges, unknown names), start states, batch sizes, actions, and the
step on which a walker's state stops being a solution of its dynamics."""

import itertools
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs.envs import mujoco_walker as mw
from biped_envs.envs.arguments import env_parameters, task_parameters
from biped_envs.envs.compass_gait import CompassGaitEnv, rates_limit
from biped_envs.models import walker as wk
from biped_envs.models.params import check_integer, check_pair, check_range
from biped_envs.vector import CompassGaitVectorEnv
from conftest import load_script

ROOT = Path(__file__).resolve().parent.parent
# Arguments that are no numbers (each checked on its own below) and those whose valid range depends on another.
NOT_NUMBERS = {"task", "walker", "init_state", "render_mode", "foot_contact"}
PAIRS = {"push_force_range", "stance_half_angle_range"}
NOT_REAL = ["0.5", True, np.bool_(False), 0.5 + 0j, None, [0.5]]


def _numeric(names):
    return [name for name in names if name not in NOT_NUMBERS | PAIRS]


ANALYTIC_CASES = [("biped_envs/CompassGaitRecover-v0", name) for name in
                  _numeric(env_parameters(CompassGaitEnv) + task_parameters("Recover"))]
MUJOCO_CASES = [(f"biped_envs/{kind.capitalize()}WalkerRecover-v0", name) for kind in mw.WALKERS for name in
                _numeric([n for n in env_parameters(mw.MujocoWalkerEnv)
                          if n not in mw.PHYSICAL_KWARGS or n in mw.PHYSICAL_PARAMETERS[kind]])]


def _takes_none(env_id: str, name: str) -> bool:
    """None is this argument's default: the task's slope, the middle of the foot, Table 6.1's friction pair, the
    reward version's alive bonus, the MuJoCo walker's own value."""
    return name in ("slope", "ankle_from_heel", "friction", "static_friction", "dynamic_friction",
                    "healthy_reward") or "Walker" in env_id and name in mw.PHYSICAL_KWARGS


@pytest.mark.parametrize("env_id, name, value", [
    (env_id, name, value) for env_id, name in ANALYTIC_CASES + MUJOCO_CASES for value in NOT_REAL
    if not (value is None and _takes_none(env_id, name))])
def test_every_number_must_be_a_real_number(env_id, name, value):
    with pytest.raises(ValueError, match=name):
        gym.make(env_id, **{name: value})


@pytest.mark.parametrize("env_id", ["biped_envs/CompassGaitRecover-v0", "biped_envs/FootedWalkerRecover-v0"])
@pytest.mark.parametrize("name, value, words", [
    ("min_steps", math.inf, r"min_steps must be an integer in \[0, inf\]"),
    ("min_steps", 2.5, "min_steps must be an integer"),
    ("push_force_range", 3.0, r"push_force_range must be a pair \(low, high\)"),
    ("push_force_range", "ab", r"push_force_range must be a pair"),
    ("push_force_range", (10.0, "20"), r"push_force_range\[1\] must be a real number"),
    ("push_force_range", (30.0, 20.0), r"push_force_range\[1\] must lie in \[30.0, 10000.0\]"),
    ("width", 0, r"width must be an integer in \[1, 16384\]"),
    ("height", -3, "height must be an integer"),
    ("height", math.nan, "height must be an integer"),
    ("width", 2.5, "width must be an integer"),
])
def test_task_and_image_arguments_name_their_range(env_id, name, value, words):
    with pytest.raises(ValueError, match=words):
        gym.make(env_id, **{name: value})


def test_the_range_checks_take_real_numbers_of_every_kind():
    assert check_range("x", np.float32(0.5), 0.0, 1.0) == 0.5 and check_range("x", np.array(1), 0.0, 1.0) == 1.0
    assert check_integer("n", 4.0, 1) == 4 and check_integer("n", np.int64(2**62), 1) == 2**62
    assert check_pair("p", np.array([1.0, 2.0]), 0.0, 3.0) == (1.0, 2.0)


@pytest.mark.parametrize("env_id", ["biped_envs/CompassGaitWalk-v0", "biped_envs/KneeWalkerStart-v0"])
def test_an_unknown_kwarg_names_what_the_env_takes(env_id):
    with pytest.raises(TypeError, match=r"unexpected keyword argument\(s\) \['speed'\]; it accepts .*'dt'.*"
                                        r"'target_speed'"):
        gym.make(env_id, speed=1.0)


def test_the_mujoco_envs_take_no_gravity_and_say_so():
    with pytest.raises(TypeError, match=r"\['gravity'\]"):
        gym.make("biped_envs/FootedWalkerWalk-v0", gravity=9.81)
    assert "take no `gravity`" in (ROOT / "docs" / "kwargs.md").read_text()


def test_docs_kwargs_md_is_what_the_code_accepts():
    assert (ROOT / "docs" / "kwargs.md").read_text() == load_script("kwargs_doc").render(), \
        "run python scripts/kwargs_doc.py"


def test_the_analytic_envs_render_at_the_size_asked():
    env = gym.make("biped_envs/CompassGaitWalk-v0", render_mode="rgb_array", width=120, height=90)
    env.reset(seed=0)
    assert env.render().shape == (90, 120, 3)


# --- start states ---------------------------------------------------------------------------------------------
FEET_TOGETHER = [[0.0, 0.0, 0.0, 0.0], [-0.0, 0.0, 0.0, 0.0], [0.0, -0.0, -0.0, 0.0]]


@pytest.mark.parametrize("state", FEET_TOGETHER)
def test_standing_with_the_feet_together_is_refused_single_and_batched(state):
    with pytest.raises(ValueError, match="feet together"):
        gym.make("biped_envs/CompassGaitWalk-v0", init_state=state)
    env = gym.make("biped_envs/CompassGaitWalk-v0")
    with pytest.raises(ValueError, match="feet together"):
        env.reset(options={"init_state": state})
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=3)
    with pytest.raises(ValueError, match="feet together"):
        envs.reset(options={"init_state": state})
    rows = np.array([[-0.2, 0.2, 0.0, 0.0], state, [-0.3, 0.3, 1.0, 0.2]])
    with pytest.raises(ValueError, match="feet together"):
        envs.reset(options={"init_state": rows})
    # With a leg length at which L sin 2θ underflows, a θ that is not zero is together too.
    with pytest.raises(ValueError, match="feet together"):
        gym.make("biped_envs/CompassGaitWalk-v0", leg_length=1e-300, leg_com=5e-301, foot_length=0.0,
                 init_state=[-1e-30, 1e-30, 0.0, 0.0])


@pytest.mark.parametrize("state", [[0.1, 0.2, 0.3], "abcd", [[0.1, 0.2], [0.3]], [0.1, 0.2, 0.3, 1j],
                                   [True, False, False, True], [0.1, 0.2, math.nan, 0.0], [1.6, 0.0, 0.0, 0.0]])
def test_a_start_state_must_be_four_finite_real_numbers_with_the_hip_above_ground(state):
    with pytest.raises(ValueError, match="init_state"):
        gym.make("biped_envs/CompassGaitWalk-v0", init_state=state)


def test_every_other_start_state_can_be_simulated():
    """A grid over the validated states, the special ones included (feet crossed, legs together with and without
    rates, tiny and zero rates, near-horizontal legs): each resets and steps under random torques without an
    exception, with finite observations and rewards."""
    angles = [-1.5, -0.3, -1e-8, -1e-300, 0.0, 1e-300, 0.01, 0.7, 1.5]
    rates = [0.0, -1e-300, 1.0, -10.0]
    env = gym.make("biped_envs/CompassGaitWalk-v0").unwrapped
    rng = np.random.default_rng(0)
    tried = 0
    for state in itertools.product(angles, angles, rates, rates):
        if state[2] == state[3] == 0.0 and state[1] == -state[0] and state[0] == 0.0:
            continue  # the feet together (above)
        env.reset(options={"init_state": state})
        for _ in range(3):
            obs, reward, terminated, _, _ = env.step(rng.uniform(-1, 1, 3))
            assert np.isfinite(obs).all() and math.isfinite(reward), state
            if terminated:
                break
        tried += 1
    assert tried == len(angles) ** 2 * len(rates) ** 2 - 1


# --- batch sizes ----------------------------------------------------------------------------------------------
@pytest.mark.parametrize("num_envs, words", [
    (math.nan, r"num_envs must be an integer in \[1, inf\], got nan"),
    (math.inf, "num_envs must be an integer"),
    (None, "num_envs must be an integer"),
    ("4", "num_envs must be an integer"),
    (2.5, "num_envs must be an integer"),
    (0, "num_envs must be an integer"),
    (True, "num_envs must be an integer"),
    (10**13, r"num_envs=10000000000000 would need about .* GiB .*; this machine has .* GiB"),
])
def test_a_bad_batch_size_is_refused_up_front(num_envs, words):
    with pytest.raises(ValueError, match=words):
        CompassGaitVectorEnv(num_envs=num_envs)
    with pytest.raises(ValueError, match=words):
        gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=num_envs)


# --- actions of the batch -------------------------------------------------------------------------------------
@pytest.mark.parametrize("actions", [np.zeros((3, 4)), np.zeros(12), np.zeros((4, 3, 1)), np.zeros((1, 4, 3)),
                                     np.zeros((5, 3)), [[0.0, 0.0, 0.0]] * 3, np.zeros((4, 3), dtype=complex)])
def test_the_batch_never_reshapes_actions(actions):
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=4)
    envs.reset(seed=0)
    with pytest.raises(ValueError, match=r"Action dimension mismatch. Expected \(4, 3\)|real numbers"):
        envs.step(actions)
    envs.step([[0.0, 0.1, 0.2]] * 4)  # nested lists of the right shape are actions


def test_a_huge_finite_action_saturates_in_the_batch():
    envs = [gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=2) for _ in range(2)]
    for e in envs:
        e.reset(seed=0)
    one = envs[0].step(np.array([[1.0, -1.0, 1.0]] * 2))
    huge = envs[1].step(np.array([[1e308, -1e308, 1e300]] * 2))
    assert np.array_equal(one[0], huge[0]) and np.array_equal(one[1], huge[1])


# --- divergence -----------------------------------------------------------------------------------------------
def _random_steps(env, episodes: int, seed: int):
    """Every step of ``episodes`` episodes of ``env`` under uniform random actions."""
    env.action_space.seed(seed)
    for episode in range(episodes):
        env.reset(seed=seed + episode)
        while True:
            step = env.step(env.action_space.sample())
            yield step
            if step[2] or step[3]:
                break


def test_the_analytic_walker_ends_on_the_step_that_diverges():
    """leg_com → L puts the leg's mass at the hip: a swing leg of inertia m b² ≈ 5e-6 kg m² under 30 N m spins up
    past what the 0.01 s RK8 substep resolves, and used to return NaN or −59,000 rewards and rates of 1e20 with
    terminated False for a step before saying "diverged"."""
    env = gym.make("biped_envs/CompassGaitWalk-v0", leg_com=0.999)
    limit = rates_limit(0.01)
    assert limit == math.pi / 0.01
    diverged = 0
    for obs, reward, terminated, truncated, info in _random_steps(env, 40, seed=100):
        assert np.isfinite(obs).all() and math.isfinite(reward) and abs(reward) < 10.0
        assert np.abs(obs[[2, 3, 5]]).max() <= limit
        if info["fall_reason"] == "diverged":
            diverged += 1
            assert terminated and info["fallen"] and info["reward_alive"] == 0.0
            assert info["reward_energy"] == 0.0 and info["distance"] == pytest.approx(info["distance"])
        else:
            assert not terminated or info["fall_reason"] in wk.FALL_REASONS[1:]
    assert diverged >= 10


def test_a_diverged_step_ends_where_the_walker_was():
    """The step that diverges returns the state the walker was in when it began (the reset here), fallen."""
    env = gym.make("biped_envs/CompassGaitWalk-v0", leg_com=0.999)
    for seed in range(200):
        start, _ = env.reset(seed=seed)
        obs, reward, terminated, _, info = env.step(np.array([1.0, -1.0, 1.0]))
        if info["fall_reason"] == "diverged":
            break
    assert terminated and np.array_equal(obs[:6], start[:6]) and info["distance"] == 0.0
    assert env.unwrapped.state[wk.MODE] == wk.FALLEN


def test_the_mujoco_walker_ends_on_the_step_that_diverges():
    env = gym.make("biped_envs/CompassWalkerWalk-v0", leg_com=0.999)
    limit = math.pi / env.unwrapped._timestep
    diverged = 0
    for obs, reward, terminated, truncated, info in _random_steps(env, 5, seed=0):
        assert np.isfinite(obs).all() and math.isfinite(reward)
        assert np.abs(obs[[2, 3, 5]]).max() <= limit
        diverged += info["fall_reason"] == "diverged"
        assert terminated or info["fall_reason"] != "diverged"
    assert diverged >= 1


@pytest.mark.parametrize("value", ["sliding", "", None, 1, [0.5], ("rigid",)])
def test_the_foot_contact_is_one_of_the_named_models(value):
    with pytest.raises(ValueError, match="foot_contact must be one of"):
        gym.make("biped_envs/CompassGaitWalk-v1", foot_contact=value)


@pytest.mark.parametrize("env_id", ["biped_envs/CompassGaitWalk-v1", "biped_envs/FootedWalkerWalk-v1"])
def test_a_task_instance_takes_the_id_s_settings_only_when_it_holds_them(env_id):
    from biped_envs.tasks import WalkTask

    gym.make(env_id, task=WalkTask(reward_version=1)).close()  # -v1 registers reward_version=1: the same
    with pytest.raises(ValueError, match=r"\['reward_version'\] given with a Task instance that holds other"):
        gym.make(env_id, task=WalkTask(reward_version=0))

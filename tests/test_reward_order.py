"""Rewards whose order agrees with success (biped_envs.tasks, reward_version; the -v1 IDs): each term against
hand-computed values, the kernels against the methods, the registrations, and the order on recorded episodes of
every -v1 ID (scripts/reward_order.py records them: standing, falling after three steps, the thesis rule's success)."""

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs.envs.mujoco_ids import MUJOCO_ENVS, VERSION_KWARGS, versioned_id
from biped_envs.models.rewards import kernel_is_success, kernel_reward_terms
from biped_envs.tasks import EpisodeSummary, StepOutcome, make_task
from conftest import load_script

reward_order = load_script("reward_order")
V1_IDS = [versioned_id(env_id, 1) for env_id in reward_order.BASE_IDS]
WEIGHT_LENGTH = 20.0 * 9.81 * 1.0  # m_total g L of the default analytic walker (J)


def _task(name: str, version: int, **kwargs):
    task = make_task(name, reward_version=version, **kwargs)
    task.weight_length = WEIGHT_LENGTH
    return task


def _outcome(speed: float, work: float = 0.0, action=(0.0, 0.0, 0.0), fallen: bool = False) -> StepOutcome:
    return StepOutcome(dx=speed * 0.01, dt=0.01, positive_work=work, action=np.array(action), fallen=fallen)


def _kernel_terms(task, outcome: StepOutcome) -> tuple[float, ...]:
    return kernel_reward_terms(task.kernel_coefficients(), outcome.dx, outcome.dt, outcome.positive_work,
                               *outcome.action, outcome.fallen)


# ------------------------------------------------------------------------------------------------ each term
@pytest.mark.parametrize("version, alive", [(0, 1.0), (1, 0.0)])
def test_passive_terms_are_the_hips_speed_the_alive_bonus_of_the_version_work_and_control(version, alive):
    task = _task("Passive", version)
    outcome = _outcome(0.4, work=2.0, action=(0.1, -0.2, 0.3))
    terms = task.reward_terms(outcome)
    assert terms["forward"] == pytest.approx(0.4, rel=1e-12)  # Δx / dt
    assert terms["alive"] == alive
    assert terms["energy"] == pytest.approx(-2.0 / 196.2, rel=1e-12)  # −ΔW⁺ / (m g L)
    assert terms["ctrl"] == pytest.approx(-1e-3 * (0.01 + 0.04 + 0.09), rel=1e-12)
    assert tuple(terms.values()) == _kernel_terms(task, outcome)  # bit for bit, in the order of the names
    assert task.kernel_term_names() == tuple(terms)


# (hip speed, speed term at the target 0.5 m/s): v/v* below the target, 2 − v/v* above it, never below −1.
SPEED_CASES = [(0.0, 0.0), (0.25, 0.5), (0.5, 1.0), (0.75, 0.5), (1.0, 0.0), (1.25, -0.5), (2.0, -1.0),
               (-0.25, -0.5), (-1.0, -1.0)]


@pytest.mark.parametrize("name", ["Walk", "Start", "Recover"])
@pytest.mark.parametrize("version", [0, 1])
def test_level_ground_speed_term_is_linear_in_the_speed_up_to_the_target(name, version):
    task = _task(name, version)
    for speed, expected in SPEED_CASES:
        outcome = _outcome(speed)
        terms = task.reward_terms(outcome)
        assert terms["speed"] == pytest.approx(expected, abs=1e-12), speed
        assert tuple(terms.values()) == _kernel_terms(task, outcome)
    assert _task(name, version, speed_reward_weight=2.0).reward_terms(_outcome(0.25))["speed"] == pytest.approx(1.0)


@pytest.mark.parametrize("name, v0_alive", [("Passive", 1.0), ("Walk", 0.2), ("Start", 0.2), ("Recover", 0.2)])
def test_the_alive_bonus_is_v0s_and_none_in_v1_unless_asked_for(name, v0_alive):
    for version, alive in ((0, v0_alive), (1, 0.0)):
        task = _task(name, version)
        assert task.reward_terms(_outcome(0.3))["alive"] == alive
        assert task.reward_terms(_outcome(0.3, fallen=True))["alive"] == 0.0
        assert _kernel_terms(task, _outcome(0.3))[1] == alive
    assert _task(name, 1, healthy_reward=0.5).reward_terms(_outcome(0.3))["alive"] == 0.5


def test_standing_still_earns_nothing_in_v1_and_the_alive_bonus_in_v0():
    still = _outcome(0.0)
    for name, v0_reward in (("Passive", 1.0), ("Walk", 0.2), ("Start", 0.2), ("Recover", 0.2)):
        assert sum(_task(name, 0).reward_terms(still).values()) == v0_reward
        assert sum(_task(name, 1).reward_terms(still).values()) == 0.0


# ------------------------------------------------------------------------------------------------ success
def _summary(distance: float, duration: float = 10.0, steps: int = 6, fallen: bool = False,
             at_rest: bool = False) -> EpisodeSummary:
    return EpisodeSummary(fallen=fallen, steps_taken=steps, at_rest=at_rest, distance=distance, duration=duration)


@pytest.mark.parametrize("name, version, shuffle_succeeds", [
    ("Start", 0, True), ("Start", 1, False),  # v1: Start asks for Walk's mean speed
    ("Walk", 0, False), ("Walk", 1, False),
    ("Recover", 0, True), ("Recover", 1, True),
    ("Passive", 0, True), ("Passive", 1, True),
])
def test_a_shuffle_at_003_m_per_s_is_a_success_only_where_no_mean_speed_is_asked(name, version, shuffle_succeeds):
    task = _task(name, version)
    cases = [(_summary(0.3), shuffle_succeeds),  # 0.03 m/s
             (_summary(2.5), True),  # exactly half the target speed on average
             (_summary(2.49), not task.asks_mean_speed),
             (_summary(5.0, fallen=True), False), (_summary(5.0, at_rest=True), False),
             (_summary(5.0, steps=task.min_steps - 1), False)]
    c = task.kernel_coefficients()
    for summary, expected in cases:
        assert bool(task.is_success(summary)) == expected, summary
        assert kernel_is_success(c, summary.fallen, summary.steps_taken, summary.at_rest, summary.distance,
                                 summary.duration) == expected, summary


def test_success_and_rewards_come_back_as_arrays_for_a_batch():
    task = _task("Start", 1)
    summary = EpisodeSummary(fallen=np.array([False, False]), steps_taken=np.array([6, 6]),
                             at_rest=np.array([False, False]), distance=np.array([0.3, 3.0]),
                             duration=np.array([10.0, 10.0]))
    assert task.is_success(summary).tolist() == [False, True]


@pytest.mark.parametrize("value", [2, -1, 0.5, True, "1"])
def test_a_reward_version_out_of_range_raises_value_error_naming_it(value):
    with pytest.raises(ValueError, match="reward_version"):
        make_task("Walk", reward_version=value)


# ------------------------------------------------------------------------------------------------ registration
def test_every_id_is_registered_in_every_version_with_the_versions_kwargs():
    assert len(V1_IDS) == 4 + len(MUJOCO_ENVS)
    for base_id in reward_order.BASE_IDS:
        base = gym.spec(base_id)
        for version, extra in VERSION_KWARGS.items():
            spec = gym.spec(versioned_id(base_id, version))
            assert spec.kwargs == {**base.kwargs, **extra}
            assert (spec.entry_point, spec.vector_entry_point, spec.max_episode_steps) == (
                base.entry_point, base.vector_entry_point, base.max_episode_steps)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # Gymnasium: "-v0 is out of date"
        assert gym.make("biped_envs/FootedWalkerStart-v0").unwrapped.task.reward_version == 0
    assert gym.make("biped_envs/FootedWalkerStart-v1").unwrapped.task.reward_version == 1
    with pytest.raises(ValueError, match="-v0"):
        versioned_id("biped_envs/FootedWalkerStart-v1", 2)


def test_v0_still_pays_standing_still_its_alive_bonus():
    """Agents trained on -v0 see what they were trained on: standing on CompassGaitStart-v0 returns 200."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        env = gym.make("biped_envs/CompassGaitStart-v0")
    episode = reward_order.run(env, "standing", 0)
    assert episode.ret == pytest.approx(200.0, abs=1e-9) and not episode.success and episode.control_steps == 1000


# ------------------------------------------------------------------------------------------------ the order
def _first(env, kind: str, wanted, seeds=range(5)):
    """The first recorded episode of ``kind`` over ``seeds`` that is ``wanted``."""
    for seed in seeds:
        episode = reward_order.run(env, kind, seed)
        if wanted(episode):
            return episode
    pytest.fail(f"no {kind} episode over seeds {list(seeds)}")


@pytest.mark.parametrize("env_id", V1_IDS)
def test_success_earns_more_than_falling_after_three_steps_and_falling_at_least_standing_still(env_id):
    """On 10 s episodes (Recover's are 20 s; docs/rewards.md has those): a shorter success earns less, a harder
    test of its lead over the falls."""
    env = gym.make(env_id, max_episode_steps=1000)
    standing = reward_order.run(env, "standing", 0)
    falling = _first(env, "falling", lambda e: e.fallen)
    success = _first(env, "success", lambda e: e.success)
    assert falling.steps_taken >= reward_order.FALL_AFTER_STEPS
    assert standing.distance == pytest.approx(0.0, abs=0.02) or standing.fallen
    assert success.ret > falling.ret >= standing.ret, (success, falling, standing)
    assert math.isclose(success.ret, sum(success.terms.values()), rel_tol=1e-9)
    assert success.terms["alive"] == 0.0

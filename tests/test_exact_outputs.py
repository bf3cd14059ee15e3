"""Every reward term and ``info`` entry of a step against its definition, recomputed by hand from the step's other
outputs and the walker's parameters, for the single env and the batch (issue 20: docs/mutation.md lists the
mutants of the reward, success and info computations that these kill)."""

import math

import gymnasium as gym
import numpy as np
import pytest

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs.models import walker as wk
from biped_envs.tasks import EpisodeSummary, StepOutcome, make_task

# Small torques: the walkers take steps, succeed for a while, then fall (slip) inside the 300 steps.
ACTIONS = 0.05 * np.array([[0.3, -0.2, 0.1], [-0.5, 0.4, 0.0], [1.7, -0.1, 0.2]])
G = 9.81


def _expected_terms(task, dx: float, dt: float, work: float, action, fallen: bool) -> dict[str, float]:
    """The task's terms by the formulas of biped_envs.tasks' module docstring."""
    a = np.clip(action, -1.0, 1.0)
    if task.name == "Passive":
        progress = {"forward": task.forward_reward_weight * dx / dt}
    else:
        v, target = dx / dt, task.target_speed
        progress = {"speed": task.speed_reward_weight * max(-1.0, 1.0 - abs(v - target) / target)}
    return {**progress, "alive": 0.0 if fallen else task.healthy_reward,
            "energy": -task.energy_cost_weight * work / task.weight_length,
            "ctrl": -task.ctrl_cost_weight * float(a @ a)}


def _expected_success(task, steps: int, at_rest: bool, fallen: bool, distance: float, duration: float) -> bool:
    fast_enough = distance >= 0.5 * task.target_speed * duration if task.asks_mean_speed else True
    return (not fallen) and steps >= task.min_steps and not at_rest and fast_enough


@pytest.mark.parametrize("env_id, kwargs", [
    ("biped_envs/CompassGaitPassive-v0", {"forward_reward_weight": 1.5, "ctrl_cost_weight": 0.1, "min_steps": 1}),
    ("biped_envs/CompassGaitWalk-v0", {"target_speed": 0.4, "energy_cost_weight": 2.0, "ctrl_cost_weight": 0.05,
                                       "min_steps": 1}),
    ("biped_envs/CompassGaitRecover-v1", {"healthy_reward": 0.3, "speed_reward_weight": 0.7, "min_steps": 0,
                                          "push_interval": 0.5}),
], ids=["Passive", "Walk", "Recover-v1"])
def test_each_term_and_info_entry_of_a_step_is_its_definition(env_id, kwargs):
    env = gym.make(env_id, **kwargs)
    base = env.unwrapped
    task, params, dt = base.task, base.params, base.dt
    assert task.weight_length == pytest.approx(params.total_mass * G * params.leg_length, rel=1e-12)
    _, info = env.reset(seed=4)
    x0, x, work = info["x_position"], info["x_position"], info["positive_work"]
    assert info["distance"] == 0.0 and work == 0.0 and info["steps_taken"] == 0 and info["cot"] == 0.0
    successes = strikes = 0
    for k in range(300):
        action = ACTIONS[k % len(ACTIONS)]
        _, reward, terminated, truncated, info = env.step(action.astype(np.float32))
        fallen = info["fallen"]
        expected = _expected_terms(task, info["x_position"] - x, dt, info["positive_work"] - work,
                                   action.astype(np.float32).astype(np.float64), fallen)
        for name, value in expected.items():
            assert info["reward_" + name] == pytest.approx(value, rel=1e-9, abs=1e-12), name
        assert reward == pytest.approx(sum(expected.values()), rel=1e-9, abs=1e-12)
        assert terminated == fallen and (info["fall_reason"] != "") == fallen and not truncated
        distance = info["x_position"] - x0
        assert info["distance"] == pytest.approx(distance, abs=1e-12)
        cot = info["positive_work"] / (params.total_mass * G * distance) if distance > 0 else (
            0.0 if info["positive_work"] == 0.0 else math.inf)
        assert info["cot"] == pytest.approx(cot, rel=1e-9)
        at_rest = base.state[wk.MODE] == wk.REST
        assert info["is_success"] == _expected_success(task, info["steps_taken"], at_rest, fallen, distance,
                                                       (k + 1) * dt)
        assert info["heel_strike"] == (info["steps_taken"] == strikes + 1)
        x, work, strikes = info["x_position"], info["positive_work"], info["steps_taken"]
        successes += info["is_success"]
        if terminated:
            break
    assert terminated and strikes >= 1 and 0 < successes < k + 1  # each case reached: steps, success, a fall


def test_the_control_cost_is_that_of_the_action_clipped_to_its_bounds():
    env = gym.make("biped_envs/CompassGaitWalk-v0", ctrl_cost_weight=0.5)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([3.0, -0.5, -2.0], dtype=np.float32))
    assert info["reward_ctrl"] == pytest.approx(-0.5 * (1.0 + 0.25 + 1.0), rel=1e-12)


@pytest.mark.parametrize("env_id", ["biped_envs/CompassGaitWalk-v0", "biped_envs/CompassGaitPassive-v0"])
def test_the_batch_reports_the_same_definitions_env_by_env(env_id):
    n = 3
    envs = gym.make_vec(env_id, num_envs=n, ctrl_cost_weight=0.1, min_steps=1)
    task, params, dt = envs.unwrapped.task, envs.unwrapped.params, envs.unwrapped.dt
    _, info = envs.reset(seed=7)
    x0, x, work = info["x_position"].copy(), info["x_position"].copy(), info["positive_work"].copy()
    for k in range(60):
        actions = np.roll(ACTIONS, k, axis=0).astype(np.float32)
        _, rewards, terminated, _, info = envs.step(actions)
        if terminated.any():
            break
        for i in range(n):
            expected = _expected_terms(task, info["x_position"][i] - x[i], dt, info["positive_work"][i] - work[i],
                                       actions[i].astype(np.float64), False)
            for name, value in expected.items():
                assert info["reward_" + name][i] == pytest.approx(value, rel=1e-9, abs=1e-12), name
            assert rewards[i] == pytest.approx(sum(expected.values()), rel=1e-9, abs=1e-12)
            distance = info["x_position"][i] - x0[i]
            assert info["distance"][i] == pytest.approx(distance, abs=1e-12)
            if distance > 0:
                assert info["cot"][i] == pytest.approx(info["positive_work"][i] / (params.total_mass * G * distance),
                                                       rel=1e-9)
            at_rest = envs.unwrapped.states[i, wk.MODE] == wk.REST
            assert info["is_success"][i] == _expected_success(task, info["steps_taken"][i], at_rest, False,
                                                              distance, (k + 1) * dt)
        x, work = info["x_position"].copy(), info["positive_work"].copy()
    assert k > 10


# ------------------------------------------------------------------------------------------- the tasks' values
@pytest.mark.parametrize("speed, score", [(0.0, 0.0), (0.25, 0.5), (0.5, 1.0), (0.75, 0.5), (1.0, 0.0),
                                          (1.25, -0.5), (2.0, -1.0), (-0.5, -1.0)])
def test_the_speed_term_is_one_at_the_target_falling_by_the_relative_error_to_minus_one(speed, score):
    task = make_task("Walk", speed_reward_weight=2.0)
    terms = task.reward_terms(StepOutcome(dx=speed * 0.02, dt=0.02, positive_work=0.0, action=np.zeros(3),
                                          fallen=False))
    assert terms["speed"] == pytest.approx(2.0 * score, abs=1e-12)


@pytest.mark.parametrize("name, steps, at_rest, fallen, distance, success", [
    ("Walk", 5, False, False, 1.25, True),  # exactly half the target speed over 5 s, exactly min_steps
    ("Walk", 5, False, False, 1.2499, False),
    ("Walk", 4, False, False, 3.0, False),
    ("Walk", 9, True, False, 3.0, False),
    ("Walk", 9, False, True, 3.0, False),
    ("Passive", 5, False, False, 0.0, True),  # Passive asks no mean speed
    ("Recover", 5, False, False, 0.0, True),  # nor does Recover
    ("Start", 5, False, False, 0.0, True),  # nor Start in reward_version 0
])
def test_success_is_each_condition_at_its_boundary(name, steps, at_rest, fallen, distance, success):
    task = make_task(name, min_steps=5)
    summary = EpisodeSummary(fallen=fallen, steps_taken=steps, at_rest=at_rest, distance=distance, duration=5.0)
    assert task.is_success(summary) == success


def test_start_asks_walks_mean_speed_from_reward_version_1():
    task = make_task("Start", reward_version=1, min_steps=5)
    slow, fast = (EpisodeSummary(fallen=False, steps_taken=5, at_rest=False, distance=d, duration=5.0)
                  for d in (1.2499, 1.25))
    assert not task.is_success(slow) and task.is_success(fast)


@pytest.mark.parametrize("vector", [False, True])
def test_the_reset_info_is_the_start_states_kinematics(vector):
    """The hip at L sin θ_st ahead of the stance ankle (at 0), moving at L cos θ_st θ̇_st; the start is the last
    post-impact state; nothing walked or spent yet."""
    start, L = (-0.25, 0.25, 1.2, 0.3), 0.9
    options = {"init_state": start}
    if vector:
        _, infos = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=2, leg_length=L).reset(seed=0,
                                                                                               options=options)
        info = {key: value[1] for key, value in infos.items() if not key.startswith("_")}
    else:
        _, info = gym.make("biped_envs/CompassGaitWalk-v0", leg_length=L).reset(seed=0, options=options)
    assert info["x_position"] == pytest.approx(L * math.sin(-0.25), rel=1e-12)
    assert info["x_velocity"] == pytest.approx(L * math.cos(-0.25) * 1.2, rel=1e-12)
    assert np.array_equal(info["post_impact_state"], start)
    assert info["distance"] == 0.0 and info["positive_work"] == 0.0 and info["steps_taken"] == 0
    assert info["phase"] == "single" and not info["fallen"] and info["fall_reason"] == ""


@pytest.mark.parametrize("vector", [False, True])
def test_standing_on_two_feet_the_centre_of_pressure_is_midway_between_the_ankles(vector):
    """At rest (θ_sw = −θ_st = α, no rates, no torque) each foot carries half the weight by symmetry: the centre of
    pressure lies at −L sin α from the front ankle, halfway to the rear one at −2 L sin α."""
    alpha, L = 0.2, 0.9
    options = {"init_state": (-alpha, alpha, 0.0, 0.0)}
    if vector:
        envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=2, leg_length=L)
        _, infos = envs.reset(seed=0, options=options)
        zmp, inside = infos["zmp"][0], infos["zmp_in_support"][0]
    else:
        _, info = gym.make("biped_envs/CompassGaitWalk-v0", leg_length=L).reset(seed=0, options=options)
        zmp, inside = info["zmp"], info["zmp_in_support"]
    assert zmp == pytest.approx(-L * math.sin(alpha), rel=1e-9) and inside


@pytest.mark.parametrize("duration", [0.1, 0.25])
def test_a_push_lasts_push_duration_in_the_single_and_the_batched_form(duration):
    """Stepped every 0.01 s, each push is on for duration / 0.01 control steps, the same ones in both forms."""
    task = make_task("Recover", push_interval=0.2, push_duration=duration)
    single_rng, batch_rngs = np.random.default_rng(3), [np.random.default_rng(3), np.random.default_rng(4)]
    task.reset_disturbances(single_rng)
    single = [task.push_force(0.01 * k, single_rng) for k in range(400)]
    task.reset_disturbances(batch_rngs)
    batch = np.array([task.push_force(np.full(2, 0.01 * k), batch_rngs) for k in range(400)])
    assert np.array_equal(batch[:, 0], single)
    steps = round(duration / 0.01)
    for forces in (np.array(single), batch[:, 1]):
        on = np.flatnonzero(forces)
        starts = on[np.diff(on, prepend=-2) > 1]
        starts, end = starts[:-1], starts[-1]  # the pushes before the last, which may run past the end
        assert len(starts) >= 2
        pushed = np.zeros(end, dtype=bool)
        for start in starts:
            assert np.all(forces[start:start + steps] == forces[start])
            pushed[start:start + steps] = True
        assert np.array_equal(forces[:end] != 0.0, pushed)


def test_a_batch_too_large_for_the_memory_says_how_much_it_needs_and_how_much_there_is(monkeypatch):
    import os

    from biped_envs.vector import CompassGaitVectorEnv

    pages = {"SC_PAGE_SIZE": 4096, "SC_PHYS_PAGES": 2**18}  # 1 GiB
    monkeypatch.setattr(os, "sysconf", lambda name: pages[name])
    with pytest.raises(ValueError, match=r"num_envs=1000000 would need about .* this machine has 1 GiB"):
        CompassGaitVectorEnv(num_envs=10**6)

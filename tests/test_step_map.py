"""The step-map analysis of closed-loop controllers (biped_envs.step_map) and its table in the rules-vs-PPO report."""

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import rule_baselines
from biped_envs import analysis, step_map
from biped_envs.evaluation import episode_actor
from biped_envs.tasks import THESIS_PASSIVE_STATE

ROOT = Path(__file__).resolve().parents[1]
PPO_WALK = ROOT / "trained_agents" / "ppo" / "CompassGaitWalk-v0_seed0"
SLOPE = math.radians(3.0)


def test_a_linear_maps_fixed_point_and_eigenvalues_are_the_closed_forms():
    a = np.array([[0.5, 0.2, 0.0], [0.0, -0.3, 0.1], [0.0, 0.0, 0.9]])  # triangular: eigenvalues on the diagonal
    b = np.array([0.1, -0.2, 0.3])
    fixed, change = step_map.limit_cycle(lambda z: a @ z + b, guess=np.zeros(3), settle_steps=3)
    assert fixed.residual < 1e-9  # Newton's tolerance: |z − z*| ≤ |(I − A)⁻¹| 1e-9
    assert fixed.point == pytest.approx(np.linalg.solve(np.eye(3) - a, b), abs=1e-7)
    assert np.sort(fixed.eigenvalues.real) == pytest.approx([-0.3, 0.5, 0.9], abs=1e-8)
    assert change < 1e-8  # a linear map's difference quotient does not depend on the step


def test_the_passive_walker_through_the_env_has_the_known_limit_cycle_and_eigenvalues():
    env = gym.make(step_map.WALK_ID, slope=SLOPE, max_episode_steps=100000)  # zero torque on 3°: the passive walker
    fixed, change = step_map.limit_cycle(analysis.env_stepper(env), np.array(THESIS_PASSIVE_STATE)[[0, 2, 3]])
    assert fixed.point == pytest.approx((-0.271029, 1.092384, 0.377374), abs=1e-6)  # docs/physics_numbers.md
    assert np.sort(np.abs(fixed.eigenvalues))[::-1] == pytest.approx((0.5800, 0.5800, 0.1316), abs=1e-4)
    assert change < 1e-4


@pytest.mark.parametrize("controller", ["rule:thesis", "rule:virtual_gravity", "ppo"])
def test_a_policy_driven_fixed_point_is_one_and_lies_in_its_basin(controller):
    env = gym.make(step_map.WALK_ID, max_episode_steps=100000)
    if controller == "ppo":
        from agents.policies import load_ppo

        policy = load_ppo(PPO_WALK)
    else:
        policy = rule_baselines.make(controller.removeprefix("rule:"), env)
    stepper = analysis.env_stepper(env, policy)
    fixed, _ = step_map.limit_cycle(stepper)
    assert fixed is not None
    assert np.max(np.abs(stepper(fixed.point) - fixed.point)) < 1e-9
    assert np.all(np.abs(fixed.eigenvalues) < 1.0)
    z = fixed.point
    starts = np.array([z, z + [0.005, 0.01, 0.0], [z[0], 3.0, z[2]]])  # three times too fast
    inside = step_map.still_walking(step_map.WALK_ID, policy, starts, 600, target=z)
    assert inside.tolist() == [True, True, False]


def test_the_basin_carries_a_rules_memory_through_the_batch_as_single_episodes_do():
    """The thesis rule with impact settling remembers the steps since the last heel strike (memory_size 3): the
    batched basin must give each env its own memory, as one episode per start does."""
    env = gym.make(step_map.WALK_ID, max_episode_steps=100000)
    rule = rule_baselines.make("thesis", env, extensions={"impact_settling": True})
    assert rule.memory_size == 3
    fixed, _ = step_map.limit_cycle(analysis.env_stepper(env, rule))
    z, steps = fixed.point, 400
    starts = np.array([z, z + [0.0, 0.3, 0.0], z + [0.0, -0.25, 0.0], z + [-0.1, 0.2, 0.3], [z[0], 3.0, z[2]]])
    batched = step_map.still_walking(step_map.WALK_ID, rule, starts, steps, target=z)
    single = []
    for start in starts:
        obs, _ = env.reset(options={"init_state": analysis.section_to_state(start)})
        act, last, alive = episode_actor(rule), np.full(3, np.nan), True
        for _ in range(steps):
            obs, _, terminated, truncated, info = env.step(act(obs))
            if info["heel_strike"]:
                last = analysis.state_to_section(np.asarray(info["post_impact_state"]))
            if terminated or truncated:
                alive = False
                break
        single.append(alive and np.max(np.abs(last - z)) < 1e-2)
    assert batched.tolist() == single
    assert True in single and False in single


def test_smallest_falling_brackets_each_sides_threshold_and_says_inf_where_nothing_falls():
    calls = []

    def falls(values):
        calls.append(len(values))
        return (values > 0.37) | (values < -1.2)

    forward, backward = step_map.smallest_falling(falls, 2.0, points=10, rounds=2)
    assert 0.37 < forward <= 0.37 + 2.0 / 100 and 1.2 < backward <= 1.2 + 2.0 / 100
    assert calls == [20, 20]
    assert step_map.smallest_falling(lambda v: v > 0.5, 2.0, points=4, rounds=3)[1] == math.inf
    with pytest.raises(ValueError, match="points"):
        step_map.smallest_falling(falls, 2.0, points=1)


def test_the_falling_push_is_a_bound_the_walker_survives_just_below():
    env = gym.make(step_map.WALK_ID)
    rule = rule_baselines.make("virtual_gravity", env)
    result = step_map.analyse("rule:virtual_gravity", rule, grid=3, control_steps=300, max_push=150.0, points=6,
                              rounds=2)
    assert result.moduli[0] == pytest.approx(0.5609, abs=2e-3)  # the passive 4° gait (docs/physics_numbers.md), its torque held over each 10 ms
    forward, backward = result.push
    assert 0.0 < forward < 150.0 and 0.0 < backward < 150.0
    below = 150.0 / 6 ** 2  # the second scan's spacing: the magnitude scanned just before the bound
    z = np.tile(result.fixed.point, (4, 1))
    forces = [forward - below, forward, -(backward - below), -backward]
    walking = step_map.still_walking(step_map.WALK_ID, rule, z, 300, forces=forces)
    assert walking.tolist() == [True, False, True, False]
    with pytest.raises(ValueError, match="duration"):
        step_map.SectionPushTask(duration=0.0)
    with pytest.raises(ValueError, match="forces"):
        step_map.SectionPushTask(forces=[1.0, math.nan])


def test_the_report_writes_a_step_map_row_per_controller_and_the_summary_shows_it(tmp_path):
    from agents.experiment import write_step_maps, write_summary

    folder = tmp_path / "CompassGaitWalk"
    write_step_maps(folder, "biped_envs/CompassGaitWalk-v0", ["rule:virtual_gravity", f"ppo:{PPO_WALK}"], {},
                    grid=3, control_steps=200, points=3, rounds=1)
    (tmp_path / "timings.json").write_text('{"biped_envs/CompassGaitWalk-v0": {}}')
    text = write_summary(tmp_path, "cmd", ["biped_envs/CompassGaitWalk-v0"]).read_text()
    rows = [line for line in text.splitlines() if line.startswith("| CompassGaitWalk |")]
    assert [r.split(" | ")[1] for r in rows] == ["rule:virtual_gravity", "ppo:CompassGaitWalk-v0_seed0"]
    moduli = [float(m) for m in rows[0].split(" | ")[3].split(", ")]
    assert moduli == pytest.approx([0.5601, 0.5601, 0.1118], abs=2e-3)  # about the passive 4° gait's

"""Each thesis rule does what it claims on the env it is meant for (rule_baselines)."""

import math
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
import pytest

import biped_envs  # noqa: F401
import rule_baselines
from biped_envs import analysis
from biped_envs.evaluation import episode_actor
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE, WalkTask


def run_episode(env, policy, seed, max_steps=None, on_step=None):
    obs, info = env.reset(seed=seed)
    act = episode_actor(policy)
    for _ in range(max_steps or 10**9):
        obs, _, terminated, truncated, info = env.step(act(obs))
        if on_step is not None:
            on_step(obs, info)
        if terminated or truncated:
            break
    return info


def test_virtual_gravity_at_4_degrees_walks_100_steps_with_the_zmp_inside_the_foot():
    env = gym.make("biped_envs/CompassGaitWalk-v0", max_episode_steps=20000,
                   init_state=THESIS_VIRTUAL_SLOPE_STATE)
    policy = rule_baselines.make("virtual_gravity", env, slope=math.radians(4.0))
    outside = []
    info = run_episode(env, policy, seed=0, on_step=lambda obs, info: outside.append(not info["zmp_in_support"])
                       if info["steps_taken"] < 100 else None)
    assert info["steps_taken"] >= 100 and not info["fallen"]
    assert not any(outside)


def test_virtual_gravity_on_level_ground_follows_the_passive_gait_of_its_slope():
    """Q(u) = G_0 − G_φ makes the level walker the passive walker of slope φ (up to the 10 ms zero-order hold)."""
    env = gym.make("biped_envs/CompassGaitWalk-v0")
    policy = rule_baselines.make("virtual_gravity", env, slope=math.radians(4.0))
    passive = analysis.find_fixed_point(analysis.compass_gait_stepper(CompassGaitParams(slope=math.radians(4.0))),
                                        np.array([-0.3, 1.14, 0.22]))
    level = analysis.find_fixed_point(analysis.env_stepper(env, policy), passive.point, tol=1e-9)
    assert level.stable
    assert np.max(np.abs(level.point - passive.point)) < 1e-3


def test_virtual_gravity_cost_of_transport_is_the_sine_of_its_slope():
    """Its actuators supply exactly what the slope would: m g sin φ per metre, so COT = sin φ."""
    env = gym.make("biped_envs/CompassGaitWalk-v0", init_state=THESIS_VIRTUAL_SLOPE_STATE)
    policy = rule_baselines.make("virtual_gravity", env, slope=math.radians(4.0))
    info = run_episode(env, policy, seed=0)
    assert info["cot"] == pytest.approx(math.sin(math.radians(4.0)), rel=0.03)


def test_passive_rule_is_the_zero_action():
    env = gym.make("biped_envs/CompassGaitPassive-v0")
    policy = rule_baselines.make("passive", env)
    obs, _ = env.reset(seed=0)
    action, state = policy.predict(obs)
    assert np.array_equal(action, np.zeros(3)) and state is None
    assert run_episode(env, policy, seed=0)["is_success"]


def test_ankle_push_off_brings_the_centre_of_mass_past_the_front_ankle_without_slipping():
    env = gym.make("biped_envs/CompassGaitStart-v0")
    policy = rule_baselines.make("ankle_push_off", env)
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        while info["phase"] == "double":
            action, _ = policy.predict(obs)
            obs, _, terminated, _, info = env.step(action)
            assert not terminated, info["fall_reason"]
        # The toe may unload just before the centre of mass is over the front ankle: the walker must then be
        # falling forward over it, not back.
        assert obs[0] >= 0.0 and obs[2] > 0.0
        policy.view.load(obs)
        while policy.view.centre_of_mass_x() < 0.0:
            obs, _, terminated, _, info = env.step(policy.predict(obs)[0])
            assert not terminated and obs[2] > 0.0
            policy.view.load(obs)


@pytest.mark.parametrize("env_id, target", [("biped_envs/CompassGaitStart-v0", 0.9),
                                            ("biped_envs/CompassGaitWalk-v0", 0.9),
                                            ("biped_envs/FootedWalkerStart-v0", 0.8),
                                            ("biped_envs/FootedWalkerWalk-v0", 0.9)])
def test_thesis_controller_starts_and_walks(env_id, target):
    env = gym.make(env_id)
    policy = rule_baselines.make("thesis", env)
    successes = [run_episode(env, policy, seed)["is_success"] for seed in range(20)]
    assert np.mean(successes) >= target


def test_thesis_controller_restarts_after_a_full_stop():
    env = gym.make("biped_envs/CompassGaitRecover-v0", stop_probability=1.0, push_force_range=(0.0, 0.0),
                   max_episode_steps=600)
    policy = rule_baselines.make("thesis", env)
    phases = []
    info = run_episode(env, policy, seed=0, on_step=lambda obs, info: phases.append(info["phase"]))
    assert not info["fallen"] and info["steps_taken"] >= 3  # each heel strike stops it, each time it restarts
    assert phases.count("double") > 10


def test_predict_accepts_a_batch_of_observations():
    env = gym.make("biped_envs/CompassGaitWalk-v0")
    policy = rule_baselines.make("thesis", env)
    obs, _ = env.reset(seed=0)
    single, _ = policy.predict(obs)
    batch, _ = policy.predict(np.stack([obs, obs, obs]))
    assert batch.shape == (3, 3) and batch.dtype == np.float32
    assert np.array_equal(batch[1], single) and env.action_space.contains(single)


def test_thesis_remembers_the_last_heel_strike_in_sb3_state_and_holds_the_hip_after_it():
    """On MuJoCo's soft impacts the rule keeps the hip torque at zero for ``impact_settle_time`` after the legs swap;
    the count lives in ``state``, reset by ``episode_start``; the analytic walker's rule is memoryless."""
    env = gym.make("biped_envs/FootedWalkerWalk-v0")
    policy = rule_baselines.make("thesis", env)
    assert policy.memory_size == 3 and policy.settle_steps == 4
    before, after = np.zeros(8), np.zeros(8)
    before[:4] = (0.14, -0.14, 0.8, 0.6)   # stance leg ahead of the swing leg: just before a heel strike
    after[:4] = (-0.14, 0.15, 0.8, 0.7)    # legs swapped
    _, state = policy.predict(before, episode_start=np.array([True]))
    assert state.shape == (3,) and tuple(state[:2]) == (0.14, -0.14)
    held, state = policy.predict(after, state=state, episode_start=np.array([False]))
    assert held[0] == 0.0 and state[2] == 0.0
    fresh, _ = policy.predict(after, episode_start=np.array([True]))  # no memory of the swap: the swing servo acts
    assert fresh[0] < 0.0
    for _ in range(policy.settle_steps - 1):
        held, state = policy.predict(after, state=state)
        assert held[0] == 0.0
    released, _ = policy.predict(after, state=state)
    assert released[0] == fresh[0]
    batch, states = policy.predict(np.stack([before, after]), state=np.stack([state, state]),
                                   episode_start=np.array([True, False]))
    assert states.shape == (2, 3) and states[0, 2] == policy.settle_steps + 1  # reset: counting from the start
    assert states[1, 2] == policy.settle_steps  # three steps after the swap, one more now
    assert rule_baselines.make("thesis", gym.make("biped_envs/CompassGaitWalk-v0")).memory_size == 0


def test_thesis_does_not_take_a_swing_leg_passing_the_stance_leg_for_a_heel_strike():
    """A walker rolling back swings its leg behind: the legs pass each other, each keeping its angle, and the hip
    goes on acting; only a swap of the angles is a heel strike."""
    policy = rule_baselines.make("thesis", gym.make("biped_envs/FootedWalkerWalk-v0"))
    ahead, behind = np.zeros(8), np.zeros(8)
    ahead[:4] = (-0.10, -0.11, -0.3, 0.5)   # swing foot just ahead of the stance foot, leg moving back
    behind[:4] = (-0.10, -0.09, -0.3, 0.5)  # ... and just behind it a moment later
    _, state = policy.predict(ahead, episode_start=np.array([True]))
    action, state = policy.predict(behind, state=state, episode_start=np.array([False]))
    assert state[2] == policy.settle_steps + 2 and action[0] != 0.0


def test_unknown_rule_and_bad_parameters_raise_value_error():
    env = gym.make("biped_envs/CompassGaitWalk-v0")
    with pytest.raises(ValueError, match="rule"):
        rule_baselines.make("moonwalk", env)
    with pytest.raises(ValueError, match="slope"):
        rule_baselines.make("virtual_gravity", env, slope=2.0)
    with pytest.raises(ValueError, match="ankle_stiffness"):
        rule_baselines.make("spring_damper", env, ankle_stiffness=-1.0)


@pytest.mark.parametrize("env_id, n_actions", [("biped_envs/KneeWalkerWalk-v0", 5),
                                               ("biped_envs/TorsoWalkerWalk-v0", 6)])
def test_every_rule_drives_the_knees_and_torso_of_the_mujoco_walkers(env_id, n_actions):
    """The knee gait of the rule base class (rule_baselines.limbs.KneeGait): stance knee pressed straight, both
    knees straight in double support, the swing knee flexing when no hip torque holds it, torso servoed upright."""
    env = gym.make(env_id)
    obs, _ = env.reset(seed=0)
    for name in rule_baselines.RULES:
        action, _ = rule_baselines.make(name, env).predict(obs, episode_start=np.array([True]))
        assert action.shape == (n_actions,) and env.action_space.contains(action)
        assert action[3] < 0.0  # the stance knee extends, against its stop
    assert rule_baselines.make("passive", env).predict(obs)[0][4] > 0.0  # the trailing foot is behind: it flexes
    double = obs.copy()
    double[6] = 1.0
    assert rule_baselines.make("passive", env).predict(double)[0][4] < 0.0  # both feet down: straight
    tilted = obs.copy()
    if n_actions == 6:
        tilted[12] = 0.2  # torso pitched forward
        assert rule_baselines.make("passive", env).predict(tilted)[0][5] < 0.0


def _swing_leg_state(env, hip: float, knee: float):
    """The knee walker's MuJoCo model standing on leg a with swing leg b at ``hip`` (thigh pitch) and ``knee``,
    its foot level: mass matrix of (hip, knee) with the foot's pitch held, and their gravity forces with the foot
    held by its levelling servo, a torque between shank and foot (so not MuJoCo's ankle row, which it cancels)."""
    import mujoco

    walker = env.unwrapped.walker
    walker.set_gait_state(0.0, 0.0, 0.0, 0.0)
    m, d = walker.model, walker.data
    dofs = [int(m.joint(name).dofadr[0]) for name in ("hip", "knee_b", "ankle_b")]
    d.qpos[m.joint("hip").qposadr[0]] = hip
    d.qpos[m.joint("knee_b").qposadr[0]] = knee
    d.qpos[m.joint("ankle_b").qposadr[0]] = -hip - knee
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, full)
    hold_foot_pitch = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])  # d(ankle) = −d(hip) − d(knee)
    mass = hold_foot_pitch.T @ full[np.ix_(dofs, dofs)] @ hold_foot_pitch
    gravity = -d.qfrc_bias[dofs[:2]]
    return mass, gravity


@pytest.mark.parametrize("hip, knee", [(0.3, 0.2), (-0.2, 0.9), (0.0, 0.0)])
def test_swing_leg_model_is_the_mujoco_knee_walkers_swing_leg(hip, knee):
    """rule_baselines.limbs.SwingLeg: mass matrix and gravity of the swing leg hung from a fixed hip, its foot held
    level, are MuJoCo's (point masses: up to their 1e-6 kg·m² inertias)."""
    from rule_baselines.limbs import SwingLeg

    env = gym.make("biped_envs/KneeWalkerWalk-v0")
    mass, gravity = _swing_leg_state(env, hip, knee)
    leg = SwingLeg.from_params(env.unwrapped.walker_params)
    model_mass, bias = leg.dynamics(hip, knee, 0.0, 0.0)
    np.testing.assert_allclose(model_mass, mass, atol=1e-4)
    np.testing.assert_allclose(-bias, gravity, atol=1e-3)


def _knee_walk_trace(env_id="biped_envs/KneeWalkerWalk-v0", seed=0, steps=600):
    env = gym.make(env_id)
    policy = rule_baselines.make("thesis", env)
    obs, info = env.reset(seed=seed)
    act = episode_actor(policy)
    trace = []
    for _ in range(steps):
        action = act(obs)
        next_obs, _, terminated, truncated, info = env.step(action)
        trace.append((obs, action, info))
        obs = next_obs
        if terminated or truncated:
            break
    return trace, info


@pytest.mark.parametrize("env_id, seed", [("biped_envs/KneeWalkerWalk-v0", 0), ("biped_envs/TorsoWalkerWalk-v0", 115)])
def test_thesis_walks_the_knee_walkers_with_their_knee_gait(env_id, seed):
    """On the knee and torso walkers the thesis rule walks with a knee gait: the swing knee flexes for ground
    clearance (> 0.3 rad in every step), is straight (< 0.05 rad) when its foot lands, and its servo does not
    chatter (the joint PD it replaced, at the 10 ms control step, reversed its saturated torque every step).
    Torso seed 115 landed on a knee bent 0.46 rad while the hip's retraction torque held it bent."""
    trace, info = _knee_walk_trace(env_id, seed)
    assert not info["fallen"] and info["steps_taken"] >= 6
    strikes = [i for i, (_, _, step_info) in enumerate(trace) if step_info["heel_strike"]]
    for before, after in zip(strikes, strikes[1:]):
        step = [obs for obs, _, _ in trace[before + 1:after + 1]]
        assert max(obs[9] for obs in step) > 0.3
        assert step[-1][9] < 0.05
    swing = [action[4] for obs, action, _ in trace if obs[6] < 0.5]
    reversals = sum(1 for a, b in zip(swing, swing[1:]) if a * b < 0.0 and abs(a - b) > 0.5)
    assert reversals < 0.05 * len(swing)


def test_thesis_knee_push_off_keeps_the_front_foot_on_the_ground():
    """Rule 1 on the light knee walker with its long toe: the push-off keeps the front foot loaded (at least 5 %
    of the weight) until the rear foot leaves; unshrunk, its saturated rear ankle lifted the front foot at once.
    The first control step is left out: the walker starts with its knee stops and contacts undeflected, and while
    they settle the loads swing between the feet whatever the torques (123 N / 20 N with none)."""
    env = gym.make("biped_envs/KneeWalkerStart-v0")
    policy = rule_baselines.make("thesis", env)
    obs, info = env.reset(seed=100)
    act = episode_actor(policy)
    weight = env.unwrapped.walker_params.total_mass * 9.81
    obs, _, _, _, info = env.step(act(obs))
    front_loads = []
    while obs[6] > 0.5:
        obs, _, terminated, _, info = env.step(act(obs))
        assert not terminated, info["fall_reason"]
        if obs[6] > 0.5:
            front_loads.append(env.unwrapped.walker.foot_contacts()[0].normal_force)
    assert len(front_loads) > 20 and min(front_loads) > 0.05 * weight


def test_thesis_memory_works_through_sb3_evaluate_policy():
    """SB3's evaluate_policy passes state and episode_start back as for a recurrent policy: with it the thesis
    rule walks the MuJoCo footed walker's Walk episodes to their time limit (without the memory it needs,
    ``impact_settle_time=0``, it walks none of 20 Walk episodes to the end)."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    venv = DummyVecEnv([lambda: Monitor(gym.make("biped_envs/FootedWalkerWalk-v0"))
                        for _ in range(2)])
    venv.seed(0)
    policy = rule_baselines.make("thesis", venv.envs[0])
    _, lengths = evaluate_policy(policy, venv, n_eval_episodes=2, return_episode_rewards=True)
    assert lengths == [1000, 1000]


@dataclass
class _PushedWalk(WalkTask):
    """Walk with one horizontal push on the hip of ``force`` N for 0.1 s from ``push_start`` s (set while running)."""

    force: float = 0.0
    push_start: float = math.inf

    def push_force(self, time, rng):
        return self.force if self.push_start <= time < self.push_start + 0.1 - 1e-9 else 0.0


@pytest.mark.parametrize("delay", [0.08, 0.12, 0.16])
def test_thesis_vault_push_survives_a_backward_push_in_early_stance(delay):
    """A 60 N backward push for 0.1 s, ``delay`` s after the footed walker's third heel strike, while the hip swings
    the leg forward and the stance leg slows before mid-stance: with the vault push (``vault_gain``) the stance
    ankle pushes while the stance leg alone could not vault its foot, and the walker walks on; without it
    (``extensions={"vault_push": False}``) the energy regulation, which counts the swing leg's kinetic energy, leaves the ankle idle,
    the walker stalls, rolls back and slips."""
    outcomes = {}
    for pushes in (True, False):
        task = _PushedWalk(force=-60.0)
        env = gym.make("biped_envs/FootedWalkerWalk-v0", task=task, max_episode_steps=500)
        policy = rule_baselines.make("thesis", env, extensions={"vault_push": pushes})
        strikes = 0

        def on_step(obs, info):
            nonlocal strikes
            strikes += info["heel_strike"]
            if info["heel_strike"] and strikes == 3:
                task.push_start = env.unwrapped._time + delay

        info = run_episode(env, policy, seed=0, on_step=on_step)
        assert task.push_start < 3.0
        outcomes[pushes] = info["fall_reason"]
    assert outcomes == {True: "", False: "slip"}


def test_thesis_vault_gain_is_checked():
    with pytest.raises(ValueError, match="vault_gain"):
        rule_baselines.make("thesis", gym.make("biped_envs/FootedWalkerWalk-v0"), vault_gain=-1.0)


def test_thesis_kick_guard_starts_the_knee_walker_where_the_lift_off_slipped():
    """From rest at half-angle 0.25 the knee walker's rear foot leaves pitched heel-up, the levelling servo kicks
    the swing knee into flexion and the stance foot unloads: with the hip held within 25 N·m during the kick
    (``kick_hip_limit``) the walker starts and walks, with the saturated 30 N·m hip it slips at lift-off."""
    alpha = 0.25
    env = gym.make("biped_envs/KneeWalkerStart-v0", init_state=np.array([-alpha, alpha, 0.0, 0.0]))
    assert run_episode(env, rule_baselines.make("thesis", env), seed=0)["is_success"]
    unbounded = rule_baselines.make("thesis", env, extensions={"kick_guard": False})
    info = run_episode(env, unbounded, seed=0)
    assert info["fall_reason"] == "slip" and info["steps_taken"] == 0
    with pytest.raises(ValueError, match="kick_hip_limit"):
        rule_baselines.make("thesis", env, kick_hip_limit=-1.0)
    assert rule_baselines.make("thesis", gym.make("biped_envs/TorsoWalkerStart-v0")).kick_guard is None
    assert rule_baselines.make("thesis", gym.make("biped_envs/FootedWalkerStart-v0")).kick_guard is None


def test_thesis_re_steps_the_knee_walker_out_of_a_narrow_stance():
    """Standing at half-angle 0.20 rule 1's push-off onset would lift the knee walker's front foot and its centre
    of mass is behind the front heel (no weight shift either): the rule steps the front foot out first — the
    rear leg alone on the ground, the front foot landing at least 0.9 × 0.3 out — and then starts and walks
    (without the re-step, ``extensions={"re_step": False}``, it slips at once)."""
    alpha = 0.20
    env = gym.make("biped_envs/KneeWalkerStart-v0", init_state=np.array([-alpha, alpha, 0.0, 0.0]))
    stances = []

    def note_landing(obs, info):
        if info["heel_strike"] and not stances:
            stances.append(0.5 * (obs[1] - obs[0]))

    info = run_episode(env, rule_baselines.make("thesis", env), seed=0, on_step=note_landing)
    assert info["is_success"] and stances[0] >= 0.27
    info = run_episode(env, rule_baselines.make("thesis", env, extensions={"re_step": False}), seed=0)
    assert info["fall_reason"] == "slip"
    with pytest.raises(ValueError, match="restep_half_angle"):
        rule_baselines.make("thesis", env, restep_half_angle=-0.1)
    footed = rule_baselines.make("thesis", gym.make("biped_envs/FootedWalkerStart-v0"))
    assert footed.restep is None and footed.memory_size == 3


def test_thesis_knee_walker_counts_the_ankle_work_before_rolling_back():
    """A slow landing of the knee walker (half-angle 0.30 at 0.74 rad/s, as after a push): its energy is short of
    vaulting the stance foot, but the stance ankle can push the rest of the way inside the foot's ZMP limits.
    Counting that work (``rollback_ankle_work``) the hip swings the leg forward and the walker walks on; without it
    (``extensions={"roll_back_ankle_work": False}``) the rule holds the swing leg behind to land rolling back, the stance leg stalls
    before the vertical and the walker falls (a slip)."""
    env = gym.make("biped_envs/KneeWalkerWalk-v0", init_state=np.array([-0.30, 0.30, 0.74, 0.70]),
                   max_episode_steps=400)
    info = run_episode(env, rule_baselines.make("thesis", env), seed=0)
    assert info["fall_reason"] == "" and info["steps_taken"] >= 4
    info = run_episode(env, rule_baselines.make("thesis", env, extensions={"roll_back_ankle_work": False}), seed=0)
    assert info["fall_reason"] == "slip"
    with pytest.raises(ValueError, match="rollback_ankle_work"):
        rule_baselines.make("thesis", env, rollback_ankle_work=-1.0)
    for env_id in ("biped_envs/FootedWalkerWalk-v0", "biped_envs/TorsoWalkerWalk-v0"):
        assert "roll_back_ankle_work" not in rule_baselines.make("thesis", gym.make(env_id)).extensions


def test_study_success_rates_tell_a_walking_rule_from_a_passive_one():
    """rule_baselines.study success: the thesis rule walks CompassGaitWalk's first two seeds, the passive one falls
    on level ground."""
    from rule_baselines.study import success_rates

    env_ids = ["biped_envs/CompassGaitWalk-v0"]
    assert success_rates("thesis", env_ids, {}, range(2)) == [1.0]
    assert success_rates("passive", env_ids, {}, range(2)) == [0.0]


def test_study_falls_names_the_fall_and_what_came_before_it():
    """rule_baselines.study falls: the passive walker on level MuJoCo ground falls in its first step; the analytic
    env, which has no MuJoCo walker to read pushes from, is refused."""
    from rule_baselines.study import fall_contexts

    outcomes = fall_contexts("biped_envs/FootedWalkerWalk-v0", "passive", {}, range(1), 1.0, 2.0)
    (outcome, count), = outcomes.items()
    assert count == 1 and outcome.split(" after ")[1] in ("walking", "heel strike")
    with pytest.raises(ValueError, match="MuJoCo"):
        fall_contexts("biped_envs/CompassGaitRecover-v0", "thesis", {}, range(1), 1.0, 2.0)


def test_study_friction_ratios_are_inside_the_coulomb_cone():
    """rule_baselines.study friction: |F_x| / μ F_y of fast-moving loaded MuJoCo feet — the landings of the passive
    walker's first step — lies in (0, 1]: MuJoCo's friction cone bounds it, and a foot counts only while loaded."""
    from rule_baselines.study import friction_ratios

    ratios = friction_ratios("passive", "biped_envs/FootedWalkerWalk-v0", range(100, 101))
    assert ratios.size > 0 and ratios.min() > 0.0 and ratios.max() <= 1.0 + 1e-6

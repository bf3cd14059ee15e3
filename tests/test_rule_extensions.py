"""Each extension of the thesis rule (rule_baselines.thesis.EXTENSIONS) on a hand-built observation: with it on the
rule does what the extension says, with it switched off (``extensions={name: False}``) it does what the thesis'
rule does; and the interface that switches them."""

import math

import gymnasium as gym
import numpy as np
import pytest

import biped_envs  # noqa: F401
import rule_baselines
from biped_envs.evaluation import episode_actor
from rule_baselines.base import WALKER_KINDS
from rule_baselines.knee_thesis import IDLE, LIFT
from rule_baselines.push_off import ankle_torque_inside_foot, weight_shift_torque
from rule_baselines.thesis import EXTENSIONS, default_extensions

N_OBS = {"analytic": 8, "footed": 8, "knee": 12, "torso": 14}
ENV_IDS = {"analytic": "biped_envs/CompassGaitWalk-v0", "footed": "biped_envs/FootedWalkerWalk-v0",
           "knee": "biped_envs/KneeWalkerStart-v0", "torso": "biped_envs/TorsoWalkerStart-v0"}
_ENVS = {}


def thesis(kind, **switches):
    """The thesis rule on walker ``kind`` with its default extensions, ``switches`` (name=bool) applied."""
    if kind not in _ENVS:
        _ENVS[kind] = gym.make(ENV_IDS[kind])
    return rule_baselines.make("thesis", _ENVS[kind], extensions=switches)


def observation(kind, th_st, th_sw, dth_st=0.0, dth_sw=0.0, double=False, heel_raised=False, **entries):
    """An observation of walker ``kind`` (the env docstrings' layout; knees straight and torso upright unless
    ``entries`` (index=value, as ``o9=0.4``) say otherwise)."""
    obs = np.zeros(N_OBS[kind])
    obs[:4] = th_st, th_sw, dth_st, dth_sw
    obs[6], obs[7] = float(double), float(heel_raised)
    for key, value in entries.items():
        obs[int(key[1:])] = value
    return obs


def leg_torques(policy, obs):
    """The rule's leg torques (N·m) ``[hip, stance ankle, trailing ankle]`` for one observation."""
    return policy.torques(obs)


def swing_target(policy, obs):
    """Rule 2's swing-leg target (rad) for one single-support observation."""
    policy.view.load(obs)
    return policy.swing_target(obs)


# ------------------------------------------------------------------------------------------------ the interface
def test_the_table_has_a_default_for_every_walker_and_none_only_where_the_walker_lacks_the_limb():
    for name, defaults in EXTENSIONS.items():
        assert len(defaults) == len(WALKER_KINDS), name
        straight = defaults[:3]
        if None in straight:  # knee and torso extensions only
            assert straight == (None, None, None) and defaults[4] is not None, name
    assert default_extensions("analytic") == {"vault_guard", "heel_strike_in_progress", "heel_assist", "roll_back"}
    assert default_extensions("knee") - default_extensions("torso") == {"kick_guard", "roll_back_ankle_work"}
    assert default_extensions("torso") - default_extensions("knee") == {"torso_lean"}


def test_the_docs_table_of_defaults_is_the_code_table():
    """docs/rules/thesis_extensions.md's table of defaults per walker says what EXTENSIONS says."""
    from pathlib import Path

    text = (Path(__file__).parents[1] / "docs" / "rules" / "thesis_extensions.md").read_text()
    symbols = {"✓": True, "·": False, "–": None}
    rows = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 7 and cells[0] in EXTENSIONS:
            rows[cells[0]] = tuple(symbols[c] for c in cells[1:6])
    assert rows == EXTENSIONS


def test_extensions_switch_one_or_name_all_and_bad_names_raise_value_error():
    assert thesis("knee").extensions == default_extensions("knee")
    assert thesis("knee", kick_guard=False).extensions == default_extensions("knee") - {"kick_guard"}
    env = gym.make(ENV_IDS["footed"])
    assert rule_baselines.make("thesis", env, extensions=()).extensions == frozenset()
    assert rule_baselines.make("thesis", env, extensions=["vault_push"]).extensions == {"vault_push"}
    with pytest.raises(ValueError, match="unknown"):
        rule_baselines.make("thesis", env, extensions={"moonwalk": True})
    with pytest.raises(ValueError, match="cannot apply to the footed walker"):
        rule_baselines.make("thesis", env, extensions={"kick_guard": True})
    with pytest.raises(ValueError, match="collection of names"):
        rule_baselines.make("thesis", env, extensions="vault_push")
    with pytest.raises(ValueError, match="True or False"):
        rule_baselines.make("thesis", env, extensions={"vault_push": 0})


# ------------------------------------------------------------------------------------------------ the extensions
def test_vault_guard_keeps_the_stance_ankle_from_braking_a_stance_leg_that_could_not_vault():
    """Before mid-stance with the swing leg fast (energy above the target: the regulation would brake) and the
    stance leg too slow to vault its foot with 2 J to spare: no brake with the guard, a brake without."""
    obs = observation("analytic", -0.2, 0.2, dth_st=0.75, dth_sw=4.5)
    on, off = thesis("analytic"), thesis("analytic", vault_guard=False)
    on.view.load(obs)
    assert on.view.energy() > on.target_energy and on.view.stance_vault_margin() < on.vault_reserve
    assert leg_torques(on, obs)[1] == 0.0
    assert leg_torques(off, obs)[1] < -1.0


def test_vault_push_pushes_with_the_stance_ankle_by_its_gain_times_the_shortfall():
    """The same situation on the footed walker, the stance leg slow enough that it could not vault its foot at all:
    the stance ankle pushes by ``vault_gain`` × the shortfall (inside the foot's ZMP limit) with the push; without
    it the vault guard leaves the ankle idle."""
    obs = observation("footed", -0.2, 0.2, dth_st=0.3, dth_sw=4.0)
    on, off = thesis("footed"), thesis("footed", vault_push=False)
    on.view.load(obs)
    shortfall = -on.view.stance_vault_margin()
    assert shortfall > 0.0 and on.view.energy() > on.target_energy
    hip = on.swing_hip_torque(obs)
    expected = ankle_torque_inside_foot(on.view, hip, on.energy_gain * shortfall, on.zmp_margin)
    assert expected > 1.0 and leg_torques(on, obs)[1] == pytest.approx(expected, rel=1e-12)
    assert leg_torques(off, obs)[1] == 0.0


def test_heel_strike_in_progress_walks_on_instead_of_pushing_off_a_moving_walker():
    """Both feet flat, the front leg turning at 1 rad/s (faster than any push-off from rest): on soft (MuJoCo)
    impacts the rule leaves the trailing foot to the impact (no torque); without the extension rule 1 pushes off
    with the trailing ankle, as from rest."""
    obs = observation("footed", -0.25, 0.25, dth_st=1.0, dth_sw=0.8, double=True)
    assert np.array_equal(leg_torques(thesis("footed"), obs), np.zeros(3))
    assert leg_torques(thesis("footed", heel_strike_in_progress=False), obs)[2] < -1.0


def test_heel_strike_in_progress_on_hard_impacts_swings_on_unless_the_stance_leg_cannot_vault():
    """On the analytic walker the rule walks on through the heel strike with the hip (rule 2's swing); a landing
    too slow to vault the stance foot is a stop, and rule 1 restarts it."""
    fast = observation("analytic", -0.25, 0.25, dth_st=1.2, dth_sw=0.8, double=True)
    on = thesis("analytic")
    hip, stance, trailing = leg_torques(on, fast)
    assert hip < -1.0 and stance == 0.0 and trailing == 0.0
    assert leg_torques(thesis("analytic", heel_strike_in_progress=False), fast)[0] == 0.0
    slow = observation("analytic", -0.25, 0.25, dth_st=0.2, dth_sw=0.1, double=True)
    on.view.load(slow)
    assert on.view.stance_vault_margin() < 0.0 and leg_torques(on, slow)[0] == 0.0


def test_impact_settling_holds_the_hip_for_40_ms_after_the_legs_swap():
    before = observation("footed", 0.14, -0.14, dth_st=0.8, dth_sw=0.6)
    after = observation("footed", -0.14, 0.15, dth_st=0.8, dth_sw=0.7)
    for policy, held_steps in ((thesis("footed"), 4), (thesis("footed", impact_settling=False), 0)):
        _, state = policy.predict(before, episode_start=np.array([True]))
        hips = []
        for _ in range(6):
            action, state = policy.predict(after, state=state, episode_start=np.array([False]))
            hips.append(action[0])
        assert hips[:held_steps] == [0.0] * held_steps and all(h < 0.0 for h in hips[held_steps:])
    assert thesis("footed", impact_settling=False).memory_size == 0  # no memory needed


def test_longer_steps_servo_the_swing_leg_to_0_3_rad_rather_than_0_25():
    """Past mid-stance, swing leg still at −0.25 rad: rule 2's PD (150 N·m/rad) has nothing left to do with the
    thesis' 0.25 rad step, and pulls on by 150 × 0.05 = 7.5 N·m towards the longer 0.3 rad step."""
    obs = observation("footed", 0.05, -0.25)
    assert leg_torques(thesis("footed"), obs)[0] == pytest.approx(-7.5, abs=1e-9)
    assert leg_torques(thesis("footed", longer_steps=False), obs)[0] == pytest.approx(0.0, abs=1e-9)


def test_retraction_damps_the_swing_foot_speed_over_the_ground_once_ahead():
    """Swing foot ahead of the stance foot: the hip's damper (15 N·m·s/rad) acts on θ̇_sw − cos θ_st θ̇_st / cos θ_sw
    (the foot's speed over the ground, in leg rates) rather than on θ̇_sw."""
    th_st, th_sw, dth_st, dth_sw = 0.1, -0.28, 0.6, -0.3
    obs = observation("footed", th_st, th_sw, dth_st, dth_sw)
    ground_rate = dth_sw - math.cos(th_st) * dth_st / math.cos(th_sw)
    assert leg_torques(thesis("footed", retraction=True), obs)[0] == pytest.approx(
        150.0 * (-0.3 - th_sw) - 15.0 * ground_rate, abs=1e-9)
    assert leg_torques(thesis("footed"), obs)[0] == pytest.approx(150.0 * (-0.3 - th_sw) - 15.0 * dth_sw, abs=1e-9)


def test_heel_assist_presses_the_front_heel_where_the_rear_ankle_alone_cannot_start():
    """The torso walker standing at half-angle 0.28: rule 1's onset (1.05 × 30.7 N·m) is beyond the 30 N·m ankle.
    The front ankle presses its heel (the model's heel-assist torque), which lowers the onset inside the limit;
    without the assist the front ankle is idle and the rear one asks for more than it has."""
    obs = observation("torso", -0.28, 0.28, double=True)
    on, off = thesis("torso"), thesis("torso", heel_assist=False)
    on.view.load(obs)
    assist = on.view.heel_assist_torque(on.zmp_margin)
    _, front, rear = leg_torques(on, obs)
    assert front == pytest.approx(assist) and assist > 1.0
    assert rear == pytest.approx(1.05 * on.view.push_off_onset_torque(assist)) and -rear < 30.0
    _, front, rear = leg_torques(off, obs)
    assert front == 0.0 and -rear > 30.0


def test_roll_back_sends_the_swing_foot_behind_when_the_walker_cannot_vault():
    """Before mid-stance, far too slow to carry the hip over the stance foot: the hip servoes the swing leg to
    +0.3 rad (behind), so the walker lands on both feet rolling back; without it, to −0.3 rad (ahead)."""
    obs = observation("footed", -0.2, 0.1, dth_st=0.1)
    on, off = thesis("footed"), thesis("footed", roll_back=False)
    assert swing_target(on, obs) == 0.3 and swing_target(off, obs) == -0.3
    assert leg_torques(on, obs)[0] > 0.0 > leg_torques(off, obs)[0]


def test_roll_back_counts_the_ankle_work_on_the_knee_walker():
    """A slow landing (half-angle 0.30 at 0.74 rad/s): its energy is short of vaulting the stance foot, but not with
    the work the stance ankle can still do at its ZMP limit over the 0.30 rad to the vertical."""
    obs = observation("knee", -0.30, 0.30, dth_st=0.74, dth_sw=0.70)
    on, off = thesis("knee"), thesis("knee", roll_back_ankle_work=False)
    on.view.load(obs)
    push = ankle_torque_inside_foot(on.view, 0.0, 1e6, on.zmp_margin)
    assert on.ankle_vault_work(obs) == pytest.approx(push * 0.30) and push > 5.0
    assert on.view.energy() < on.view.vault_energy() < on.view.energy() + push * 0.30
    assert swing_target(on, obs) == -0.3 and swing_target(off, obs) == 0.3


def test_front_foot_load_shrinks_the_knee_walkers_push_off_until_the_front_foot_keeps_15_percent():
    """The push-off's rate servo on a rear foot whose heel has just risen asks for a large rear-ankle torque; the
    model's front-foot load under it would fall below 15 % of the weight, so it is shrunk until the load is
    15 %; without the extension the model's friction cones alone bound it."""
    obs = observation("knee", -0.26, 0.26, double=True, heel_raised=True, o4=0.02)
    on, off = thesis("knee"), thesis("knee", front_foot_load=False)
    weight = on.params.total_mass * on.params.gravity
    rear_on, rear_off = leg_torques(on, obs)[2], leg_torques(off, obs)[2]
    on.view.load(obs)
    assert on.view.push_off_reactions(0.0, 0.0, rear_off)[1] < 0.15 * weight
    assert on.view.push_off_reactions(0.0, 0.0, rear_on)[1] == pytest.approx(0.15 * weight, rel=0.01)
    assert rear_off < rear_on < 0.0


def test_early_lift_off_lifts_the_rear_foot_once_the_front_leg_can_vault_with_1_j_to_spare():
    """Pushing off, front leg 0.05 rad short of the vertical and turning at 0.7 rad/s (it can vault its foot with
    more than 1 J to spare): the rear toe lifts and the hip swings; without the extension rule 1 pushes on until the
    front leg is past the vertical."""
    obs = observation("knee", -0.05, 0.4, dth_st=0.7, dth_sw=0.7, double=True, heel_raised=True, o4=0.3)
    on, off = thesis("knee"), thesis("knee", early_lift_off=False)
    on.view.load(obs)
    assert on.view.stance_vault_margin() > 1.0
    hip, _, trailing = leg_torques(on, obs)
    assert hip < -1.0 and trailing >= 0.0
    hip, _, trailing = leg_torques(off, obs)
    assert hip == 0.0 and trailing < 0.0


def test_torso_lean_leans_the_torso_walker_forward_where_its_ankles_cannot_start_it():
    """Standing at half-angle 0.28 (the onset beyond the ankle limit): the torso is servoed to 0.3 rad forward, its
    error capped at 0.05 rad per step (100 N·m/rad × 0.05 = 5 N·m); without the lean it is held upright (0 N·m)."""
    obs = observation("torso", -0.28, 0.28, double=True)
    on, off = thesis("torso"), thesis("torso", torso_lean=False)
    assert on.torso_lean(obs) == 0.3 and off.torso_lean(obs) == 0.0
    limit = on.torque_limits[5]
    assert on.predict(obs, episode_start=np.array([True]))[0][5] == pytest.approx(5.0 / limit, rel=1e-6)
    assert off.predict(obs, episode_start=np.array([True]))[0][5] == 0.0


def test_re_step_lifts_the_front_foot_out_of_a_stance_narrower_than_the_toe():
    """Standing at half-angle 0.20 on the knee walker (rule 1's onset would lift the front foot): the re-step starts
    (its stage LIFT in the memory), the rear ankle takes the weight and the hip carries the front leg; without it
    the thesis' guideline 4 shifts the weight onto the front foot with the front ankle."""
    obs = observation("knee", -0.20, 0.20, double=True)
    on, off = thesis("knee"), thesis("knee", re_step=False)
    action, state = on.predict(obs, episode_start=np.array([True]))
    assert state[3] == LIFT and action[0] != 0.0 and action[2] != 0.0
    assert off.memory_size == 3  # impact settling's memory only: no stage
    action, _ = off.predict(obs, episode_start=np.array([True]))
    assert action[0] == 0.0 and action[1] > 0.0 and action[2] == 0.0
    shift = leg_torques(off, obs)[1]
    assert shift == pytest.approx(weight_shift_torque(off.view), rel=1e-12)  # off.view loaded with obs
    assert thesis("knee").initial_memory()[3] == IDLE


def test_kick_guard_bounds_the_hip_while_the_swing_knee_is_kicked_into_flexion():
    """Single support just after lift-off: swing foot behind the stance foot, its knee flexing at 10 rad/s (> 3):
    the hip's torque is held within 25 N·m; not kicked (1 rad/s) or without the guard it is what rule 2 asks."""
    kicked = observation("knee", -0.15, 0.45, dth_st=0.5, o9=0.3, o11=10.0)
    on, off = thesis("knee"), thesis("knee", kick_guard=False)
    assert leg_torques(off, kicked)[0] < -25.0
    assert leg_torques(on, kicked)[0] == -25.0
    calm = kicked.copy()
    calm[11] = 1.0
    assert leg_torques(on, calm)[0] == leg_torques(off, calm)[0] < -25.0


def test_the_thesis_rule_as_printed_uses_no_extension():
    """``extensions=()``: the swing target ahead whatever the energy, no hold after a swap, no memory, no vault
    guard or push, rule 1 from any double support."""
    policy = rule_baselines.make("thesis", gym.make("biped_envs/KneeWalkerStart-v0"), extensions=())
    assert policy.memory_size == 0 and policy.restep is None and policy.kick_guard is None
    assert policy.swing.step_angle == 0.25 and not policy.swing.retract
    obs = observation("knee", -0.2, 0.1, dth_st=0.1)
    assert swing_target(policy, obs) == -0.25


# ------------------------------------------------------------------------------------------------ SB3's protocol
def test_a_rule_with_memory_refuses_predict_without_its_state_after_the_first_step():
    """Issue 18: ``predict(obs)`` without state silently dropped the thesis rule's memory on the MuJoCo walkers."""
    policy = thesis("knee")
    obs = observation("knee", -0.25, 0.25, double=True)
    action, state = policy.predict(obs, episode_start=np.array([True]))  # an episode's first step: fine
    with pytest.raises(ValueError, match="state"):
        policy.predict(obs)
    with pytest.raises(ValueError, match="state"):
        policy.predict(obs, episode_start=np.array([False]))
    assert policy.predict(obs, state=state, episode_start=np.array([False]))[0].shape == action.shape
    analytic = thesis("analytic")  # memoryless: any call is fine
    assert analytic.memory_size == 0 and analytic.predict(np.zeros(8))[1] is None


def test_sb3_evaluate_policy_and_the_readme_loop_give_the_same_episodes():
    """The README's loop (state passed back, episode_start at the first step) and SB3's evaluate_policy on a
    DummyVecEnv seeded alike run the same episodes of the thesis rule on KneeWalkerStart: the same returns and
    lengths."""
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    env_id, seeds = "biped_envs/KneeWalkerStart-v0", (1000, 1001)
    readme = []
    for seed in seeds:
        env = gym.make(env_id, max_episode_steps=300)
        policy = rule_baselines.make("thesis", env)
        obs, info = env.reset(seed=seed)
        state, start, total, steps = None, np.array([True]), 0.0, 0
        while True:
            action, state = policy.predict(obs, state=state, episode_start=start)
            start = np.array([False])
            obs, reward, terminated, truncated, info = env.step(action)
            total, steps = total + reward, steps + 1
            if terminated or truncated:
                break
        readme.append((total, steps))
    venv = DummyVecEnv([lambda: Monitor(gym.make(env_id, max_episode_steps=300)) for _ in seeds])
    venv.seed(seeds[0])
    policy = rule_baselines.make("thesis", venv.envs[0])
    returns, lengths = evaluate_policy(policy, venv, n_eval_episodes=len(seeds), return_episode_rewards=True)
    # evaluate_policy lists the episodes as they end: match them by length (they differ here)
    ours = sorted(zip(lengths, returns))
    assert [length for length, _ in ours] == sorted(steps for _, steps in readme) and len(set(lengths)) == 2
    np.testing.assert_allclose([total for _, total in ours], [total for total, _ in sorted(readme, key=lambda r: r[1])],
                               rtol=1e-5)
    act = episode_actor(policy)  # biped_envs.evaluation's actor follows the same protocol
    env = gym.make(env_id, max_episode_steps=300)
    obs, _ = env.reset(seed=seeds[0])
    assert np.array_equal(act(obs), policy.predict(obs, episode_start=np.array([True]))[0])

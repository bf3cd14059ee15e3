"""The MuJoCo walker envs: Gymnasium and SB3 API checks, the info contract, seeding, starts, validation, tasks'
pushes and stops, rendering with the tracking camera, video, and the rule baselines running on them."""

import math
import os
import warnings

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering needs EGL

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env
from stable_baselines3.common.env_checker import check_env as sb3_check_env

import rule_baselines
from biped_envs.envs.mujoco_ids import MUJOCO_ENVS, register_mujoco_envs
from biped_envs.envs.mujoco_walker import MujocoWalkerEnv
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE

register_mujoco_envs()

ONE_ID_PER_WALKER = ("biped_envs/CompassWalkerPassive-v0", "biped_envs/FootedWalkerStart-v0",
                     "biped_envs/KneeWalkerWalk-v0", "biped_envs/TorsoWalkerRecover-v0")
# docs/conventions.md, the info contract
CONTRACT = {"x_position": float, "x_velocity": float, "distance": float, "steps_taken": int, "heel_strike": bool,
            "post_impact_state": np.ndarray, "phase": str, "zmp": float, "zmp_in_support": bool, "slip": bool,
            "fallen": bool, "fall_reason": str, "positive_work": float, "cot": float, "is_success": bool}


def make(env_id, **kwargs):
    return gym.make(env_id, disable_env_checker=True, **kwargs)


def rollout(env, steps, action=None, seed=0):
    obs, info = env.reset(seed=seed)
    action = np.zeros(env.action_space.shape) if action is None else action
    observations, infos = [obs], [info]
    for _ in range(steps):
        obs, _, terminated, _, info = env.step(action)
        observations.append(obs)
        infos.append(info)
        if terminated:
            break
    return observations, infos


# ------------------------------------------------------------------------------------------ registration, API
def test_the_issue_names_twelve_ids_and_no_compass_start():
    names = {env_id.split("/")[1] for env_id in MUJOCO_ENVS}
    expected = {f"{w}Walker{t}-v0" for w in ("Footed", "Knee", "Torso") for t in ("Walk", "Start", "Recover")}
    expected |= {"CompassWalkerPassive-v0", "CompassWalkerWalk-v0", "CompassWalkerRecover-v0"}
    assert names == expected
    assert all(env_id in gym.registry for env_id in MUJOCO_ENVS)


@pytest.mark.parametrize("env_id", sorted(MUJOCO_ENVS))
def test_gymnasium_and_sb3_env_checkers_pass(env_id):
    env = make(env_id).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error", category=UserWarning)  # any checker complaint fails the test ...
        warnings.filterwarnings("ignore", message=".*infinity")  # ... but the deliberately unbounded Box
        gym_check_env(env, skip_render_check=True)
    sb3_check_env(env, warn=False)
    env.close()


@pytest.mark.parametrize("env_id", ONE_ID_PER_WALKER)
def test_info_carries_every_key_of_the_contract_with_its_type_and_the_reward_terms(env_id):
    env = make(env_id)
    _, infos = rollout(env, 5)
    for info in infos:
        for key, kind in CONTRACT.items():
            assert isinstance(info[key], kind), (key, type(info[key]))
        assert info["phase"] in ("single", "double")
        assert info["fall_reason"] in ("", "hip_ground", "lift_off", "slip", "zmp", "diverged")
        assert info["post_impact_state"].shape == (4,)
    terms = {key for key in infos[-1] if key.startswith("reward_")}
    progress = "reward_forward" if "Passive" in env_id else "reward_speed"
    assert terms == {progress, "reward_alive", "reward_energy", "reward_ctrl"}


def test_the_reward_is_the_sum_of_its_terms():
    env = make("biped_envs/FootedWalkerRecover-v0")
    env.reset(seed=3)
    _, reward, _, _, info = env.step(env.action_space.sample())
    assert reward == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")), rel=1e-12)


@pytest.mark.parametrize("env_id, kwargs", [("biped_envs/FootedWalkerRecover-v0", {"push_interval": 0.05}),
                                            ("biped_envs/TorsoWalkerWalk-v0", {})])
def test_reset_with_a_seed_replays_the_episode_exactly(env_id, kwargs):
    action = np.linspace(-0.3, 0.3, make(env_id).action_space.shape[0])
    first, first_infos = rollout(make(env_id, **kwargs), 40, action, seed=7)
    second, second_infos = rollout(make(env_id, **kwargs), 40, action, seed=7)
    assert np.array_equal(np.array(first), np.array(second))
    assert [i["x_position"] for i in first_infos] == [i["x_position"] for i in second_infos]
    other, _ = rollout(make(env_id), 1, action, seed=8)
    assert not np.array_equal(first[0], other[0])  # the start noise depends on the seed


# ------------------------------------------------------------------------------------------------- starts
@pytest.mark.parametrize("walker", ("compass", "footed", "knee", "torso"))
def test_init_state_starts_exactly_there_and_is_the_first_post_impact_state(walker):
    state = np.array([-0.25, 0.27, 1.05, 0.2])
    env = MujocoWalkerEnv(walker, "Walk", init_state=state)
    obs, info = env.reset(seed=0)
    assert obs[:4] == pytest.approx(state, abs=1e-9)
    assert info["post_impact_state"] == pytest.approx(state, abs=1e-9)
    assert info["phase"] == "single"  # the trailing foot of a post-impact state is leaving the ground
    other = np.array([-0.2, 0.2, 0.0, 0.0])  # both rates zero, θ_sw = −θ_st: at rest on both feet
    obs, info = env.reset(options={"init_state": other})
    assert obs[:4] == pytest.approx(other, abs=1e-9)
    assert info["phase"] == "double" and obs[6] == 1.0


def test_start_task_stands_on_both_feet_at_a_random_stance_width_inside_its_range():
    env = make("biped_envs/FootedWalkerStart-v0")
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        low, high = env.unwrapped.task.stance_half_angle_range
        assert low <= obs[1] <= high and obs[0] == pytest.approx(-obs[1], abs=1e-12)
        assert obs[2:4] == pytest.approx([0.0, 0.0], abs=1e-12)
        assert info["phase"] == "double" and not info["is_success"]


def test_the_passive_compass_twin_walks_down_the_slope_from_the_thesis_state():
    env = make("biped_envs/CompassWalkerPassive-v0")
    _, infos = rollout(env, 300)  # 3 s
    last = infos[-1]
    assert not last["fallen"]
    assert last["steps_taken"] == 4  # step period ≈ 0.74 s
    assert env.unwrapped.dt == pytest.approx(0.01)
    assert last["distance"] > 1.5  # ≈ 0.54 m per step
    assert last["positive_work"] == 0.0 and last["cot"] == 0.0


# ---------------------------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(walker="hexapod"), "walker must be one of"),
        (dict(walker="compass", task="Start"), "task 'Start' needs feet"),
        (dict(hip_mass=-1.0), r"hip_mass must lie in \(0.0, 10000.0\]"),
        (dict(leg_length=0.0), r"leg_length must lie in"),
        (dict(friction=0.0), r"friction must lie in \(0.0, 10.0\]"),
        (dict(foot_length=2.0), r"foot_length must lie in"),
        (dict(walker="knee", knee_height=1.5), r"knee_height must lie in"),
        (dict(walker="torso", torso_mass=0.0), r"torso_mass must lie in"),
        (dict(walker="footed", torso_mass=3.0), "torso_mass is not a parameter of the footed walker"),
        (dict(walker="knee", leg_mass=3.0), "leg_mass is not a parameter of the knee walker"),
        (dict(slope=1.0), r"slope must lie in"),
        (dict(dt=0.0), r"dt must lie in \(0.0, 0.1\]"),
        (dict(max_hip_torque=-5.0), r"max_hip_torque must lie in"),
        (dict(walker="knee", max_knee_torque=-1.0), r"max_knee_torque must lie in"),
        (dict(init_state=[0.1, 0.2]), "init_state must be 4 finite numbers"),
        (dict(init_state=[2.0, -2.0, 0.0, 0.0]), "init_state leg angles must lie in"),
        (dict(target_speed=-1.0), r"target_speed must lie in"),
        (dict(render_mode="ascii"), "render_mode must be one of"),
    ],
)
def test_bad_kwargs_raise_a_value_error_naming_the_parameter(kwargs, message):
    with pytest.raises(ValueError, match=message):
        MujocoWalkerEnv(**kwargs)


def test_masses_lengths_and_friction_reach_the_compiled_model_and_the_equivalent_params():
    env = MujocoWalkerEnv("footed", hip_mass=12.0, leg_mass=4.0, leg_length=0.9, leg_com=0.4, foot_length=0.25,
                          ankle_from_heel=0.08, friction=0.6)
    m = env.unwrapped.model
    assert m.body_mass[m.body("hip").id] == pytest.approx(12.0)
    assert m.body_mass[m.body("leg_a").id] == pytest.approx(4.0)
    assert m.geom_friction[m.geom("toe_a").id, 0] == pytest.approx(0.6)
    assert env.params == CompassGaitParams(hip_mass=12.0, leg_mass=4.0, leg_length=0.9, leg_com=0.4,
                                           foot_length=0.25, ankle_from_heel=0.08, friction=0.6)


def test_knee_walker_params_lump_each_leg_into_one_mass_at_its_centre_of_mass():
    env = MujocoWalkerEnv("torso")
    p, w = env.params, env.walker_params
    assert p.total_mass == pytest.approx(w.total_mass)
    assert p.leg_mass == pytest.approx(0.25 + 0.25 + 2.0)
    assert p.leg_com == pytest.approx((0.25 * 0.75 + 0.25 * 0.25) / 2.5)  # mid-thigh, mid-shank, foot at the ankle


@pytest.mark.parametrize("walker, n", [("compass", 3), ("footed", 3), ("knee", 5), ("torso", 6)])
def test_torque_limits_scale_each_action_entry(walker, n):
    env = MujocoWalkerEnv(walker, max_hip_torque=20.0, max_ankle_torque=15.0)
    assert env.action_space.shape == (n,)
    assert env.torque_limits[:3] == pytest.approx([20.0, 15.0, 15.0])
    assert env.torque_limits.shape == (n,)


# ------------------------------------------------------------------------------------- observation, tasks
def test_knee_and_torso_joints_follow_the_first_eight_observations():
    env = MujocoWalkerEnv("torso", "Walk", init_state=THESIS_VIRTUAL_SLOPE_STATE)
    obs, _ = env.reset()
    assert obs.shape == (14,) and obs[8:] == pytest.approx(np.zeros(6), abs=1e-9)  # straight knees, upright torso
    action = np.zeros(6)
    action[4], action[5] = 0.5, 0.3  # flex the swing knee, pitch the torso forward
    for _ in range(5):
        obs, *_ = env.step(action)
    assert obs[9] > 0.02 and obs[11] > 0.0  # swing knee flexion and its rate
    assert obs[12] > 0.0 and obs[13] > 0.0  # torso pitch and rate


def test_recover_pushes_the_hip_with_the_tasks_force():
    env = make("biped_envs/FootedWalkerRecover-v0", push_interval=0.02, push_force_range=(60.0, 60.0))
    env.reset(seed=0)
    hip = env.unwrapped.model.body("hip").id
    pushes = set()
    for _ in range(30):
        env.step(np.zeros(3))
        pushes.add(abs(float(env.unwrapped.data.xfrc_applied[hip, 0])))
    assert pushes == {0.0, 60.0}


def test_a_foot_sliding_on_its_friction_cone_is_a_slip():
    """Low friction: the passive footed walker's stance foot slides, its friction force on the Coulomb limit."""
    env = make("biped_envs/FootedWalkerWalk-v0", friction=0.2)
    env.reset(seed=0)
    for _ in range(300):
        _, _, terminated, _, info = env.step(np.zeros(3))
        if terminated:
            break
    assert info["fall_reason"] == "slip" and info["slip"]
    slipping = [c for c in env.unwrapped._contacts if c.in_contact and c.slip_speed > 0.05]
    assert slipping and all(abs(c.tangential_force) >= 0.95 * 0.2 * c.normal_force for c in slipping)


def test_a_fast_foot_far_inside_its_friction_cone_is_not_a_slip():
    """MuJoCo's soft contact takes a few milliseconds to stop a landing foot that friction holds: a foot moving at
    0.3 m/s with |F_x| = 0.25 mu F_y (what such landings show, ``python -m rule_baselines.study friction``) is no
    slip; the same foot on its cone is."""
    from biped_envs.mujoco.walker import FootContact

    env = make("biped_envs/FootedWalkerWalk-v0")
    env.reset(seed=0)
    base = env.unwrapped
    base._steps_since_heel_strike = 100
    weight = base.walker_params.total_mass * 9.81
    air = FootContact(False, 0.0, 0.0, math.nan, 0.0, (math.nan, math.nan))
    for ratio, reason in ((0.25, ""), (1.0, "slip")):
        foot = FootContact(True, weight, ratio * 0.8 * weight, 0.0, 0.3, (-0.1, 0.1))
        base._contacts = (foot, air)
        assert base._fall((True, True)) == reason


def test_a_full_stop_puts_the_walker_at_rest_on_both_feet_where_it_struck():
    env = make("biped_envs/CompassWalkerRecover-v0", stop_probability=1.0, push_interval=1e3)
    env.reset(seed=0)
    previous = None
    for _ in range(150):
        obs, _, _, _, info = env.step(np.zeros(3))
        if info["heel_strike"]:
            break
        previous = info["x_position"]
    assert info["heel_strike"] and info["steps_taken"] == 1
    assert info["phase"] == "double" and obs[2:4] == pytest.approx([0.0, 0.0])
    assert obs[1] == pytest.approx(-obs[0])
    assert abs(info["x_position"] - previous) < 0.05  # where it stopped, not back at the origin


@pytest.mark.parametrize("walker", ("CompassWalker", "FootedWalker"))
def test_a_walker_rolling_back_lands_on_the_foot_behind_and_rolls_on_as_the_analytic_walker_does(walker):
    """The swing foot's contacts are off only while it scuffs forward: rolling back, the walker lands on the foot
    behind (the analytic back landing, 0.13 s after this start) and rolls on over it, its front foot lifting, with
    the rates of the analytic mirrored impact law."""
    start = (-0.05, 0.2, -0.6, 0.0)
    landings = []
    for env in (gym.make("biped_envs/CompassGaitWalk-v0", init_state=start),
                make(f"biped_envs/{walker}Walk-v0", init_state=start)):
        env.reset(seed=0)
        for step in range(1, 100):
            obs, _, terminated, _, info = env.step(np.zeros(3, dtype=np.float32))
            if obs[0] > 0.0 or terminated:  # the stance leg is the rear one: hip ahead of its foot
                break
        assert not terminated and info["phase"] == "single" and info["steps_taken"] == 0
        landings.append((step, obs[:4]))
    (analytic_step, analytic), (mujoco_step, mujoco) = landings
    assert analytic_step == 13 and abs(mujoco_step - analytic_step) <= 1
    assert analytic[2] < 0.0 and analytic[3] < 0.0  # rolling back on the rear foot
    assert np.allclose(mujoco[:2], analytic[:2], atol=0.01) and np.allclose(mujoco[2:], analytic[2:], atol=0.08)


# ---------------------------------------------------------------------------------------- rules, rendering
@pytest.mark.parametrize("rule", ("thesis", "passive"))
def test_rule_baselines_run_unchanged_on_a_footed_env(rule):
    env = make("biped_envs/FootedWalkerStart-v0")
    policy = rule_baselines.make(rule, env)
    obs, _ = env.reset(seed=0)
    state, start = None, np.array([True])
    for _ in range(20):
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        start = np.array([False])
        assert env.action_space.contains(action)
        obs, _, terminated, _, _ = env.step(action)
        if terminated:
            break
    assert policy.torque_limits == pytest.approx(env.unwrapped.torque_limits)


def red_pixel_column(frame):
    """Mean column of the hip sphere's red pixels (rgba 0.7 0.2 0.2), or None."""
    red = (frame[..., 0] > 120) & (frame[..., 1] < 80) & (frame[..., 2] < 80)
    return np.argwhere(red)[:, 1].mean() if red.any() else None


def test_rgb_frames_follow_the_walker_with_the_tracking_camera_and_a_video_is_written(tmp_path):
    env = make("biped_envs/CompassWalkerPassive-v0", render_mode="rgb_array", width=160, height=120)
    try:
        env.reset(seed=0)
        first, start_x = env.render(), float(env.unwrapped.data.qpos[0])
    except Exception as error:  # no OpenGL context on this machine
        pytest.skip(f"offscreen rendering unavailable: {error}")
    for _ in range(60):
        env.step(np.zeros(3))
    later = env.render()
    assert first.shape == (120, 160, 3) and first.dtype == np.uint8
    assert env.unwrapped.data.qpos[0] - start_x > 0.3  # the walker moved on ...
    for frame in (first, later):  # ... and the camera with it: the hip stays in the middle of the image
        assert red_pixel_column(frame) == pytest.approx(80, abs=16)
    assert np.abs(first.astype(int) - later.astype(int)).mean() > 1.0  # the legs and the floor moved
    video = gym.wrappers.RecordVideo(env, str(tmp_path), name_prefix="passive", disable_logger=True)
    video.reset(seed=0)
    for _ in range(20):
        video.step(np.zeros(3))
    video.close()  # writes the episode recorded so far
    import imageio.v2 as imageio

    path = tmp_path / "passive-episode-0.mp4"
    assert path.stat().st_size > 1000
    with imageio.get_reader(path) as reader:
        assert reader.count_frames() == 21  # the reset frame and one per step
    env.close()


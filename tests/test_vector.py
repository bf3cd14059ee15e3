"""The batched analytic walkers (biped_envs.vector) and their stable-baselines3 adapter (agents.vec_env)."""

import copy
import math
import multiprocessing
import pickle
import time

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import biped_envs  # noqa: F401  (registers the envs)
from agents.vec_env import SB3VecEnvAdapter
from biped_envs import analysis
from biped_envs.models import batch
from biped_envs.models.params import CompassGaitParams
from biped_envs.envs import CompassGaitEnv
from biped_envs.tasks import TASKS, THESIS_PASSIVE_STATE
from biped_envs.vector import CompassGaitVectorEnv

ANALYTIC_IDS = [f"biped_envs/CompassGait{task}-v0" for task in ("Passive", "Walk", "Start", "Recover")]
AGREEMENT_TOL = 1e-10


def _actions(rng: np.random.Generator, num_envs: int, scale: float) -> np.ndarray:
    """Zero torque for the first half of the envs (they keep walking, passively or decaying), random torques of
    ``scale`` for the others (they fall and reset)."""
    actions = rng.uniform(-scale, scale, (num_envs, 3))
    actions[: num_envs // 2] = 0.0
    return actions.astype(np.float32)


def _assert_infos_agree(ours: dict, reference: dict, where: str) -> None:
    assert set(ours) == set(reference), f"{where}: keys differ: {set(ours) ^ set(reference)}"
    for key, ref in reference.items():
        value = ours[key]
        if key == "final_info":
            _assert_infos_agree(value, ref, where + " final_info")
        elif key == "final_obs":
            for mine, theirs in zip(value, ref):
                assert (mine is None) == (theirs is None), where
                if theirs is not None:
                    assert np.max(np.abs(mine - theirs)) <= AGREEMENT_TOL, where
        # Every entry, those under a False mask included: SyncVectorEnv leaves zeros (None for objects) there.
        elif ref.dtype == object or ref.dtype == np.bool_ or key.startswith("_"):
            assert value.dtype == ref.dtype and np.array_equal(value, ref), f"{where}: {key}"
        else:
            assert value.dtype == ref.dtype, f"{where}: {key} dtype {value.dtype} != {ref.dtype}"
            assert np.allclose(value, ref, rtol=0, atol=AGREEMENT_TOL, equal_nan=True), f"{where}: {key}"


@pytest.mark.parametrize("env_id", ANALYTIC_IDS)
def test_make_vec_builds_the_batched_env_with_same_step_autoreset(env_id):
    envs = gym.make_vec(env_id, num_envs=5)
    assert isinstance(envs, CompassGaitVectorEnv)
    assert envs.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    assert envs.max_episode_steps == gym.spec(env_id).max_episode_steps
    assert envs.action_space.shape == (5, 3) and envs.observation_space.shape == (5, 8)
    obs, _ = envs.reset(seed=0)
    assert obs.shape == (5, 8) and envs.observation_space.contains(obs)
    obs, rewards, terminated, truncated, _ = envs.step(np.zeros((5, 3), dtype=np.float32))
    assert obs.shape == (5, 8) and rewards.shape == terminated.shape == truncated.shape == (5,)


SLIDE_AND_ROLL = {"foot_contact": "slide_and_roll"}


# (env, kwargs, torque scale of the random half, and the least heel strikes, falls and steps with a sliding or
# rolling stance foot the run must go through)
@pytest.mark.parametrize("env_id, kwargs, scale, min_strikes, min_falls, min_moving", [
    ("biped_envs/CompassGaitPassive-v0", {"max_episode_steps": 150}, 1.0, 10, 3, 0),
    ("biped_envs/CompassGaitWalk-v0", {"max_episode_steps": 100}, 1.0, 3, 10, 0),
    ("biped_envs/CompassGaitStart-v0", {"max_episode_steps": 80}, 1.0, 5, 5, 0),
    ("biped_envs/CompassGaitRecover-v0", {"push_interval": 0.3, "stop_probability": 0.3, "max_episode_steps": 150},
     0.2, 5, 1, 0),
    ("biped_envs/CompassGaitWalk-v0", {"max_episode_steps": 100, **SLIDE_AND_ROLL}, 1.0, 3, 0, 20),
    ("biped_envs/CompassGaitPassive-v0", {"max_episode_steps": 150, "friction": 0.15, **SLIDE_AND_ROLL}, 1.0, 5, 0,
     20),
])
def test_every_env_of_the_batch_follows_gym_make_with_seed_plus_its_index(env_id, kwargs, scale, min_strikes,
                                                                          min_falls, min_moving):
    num_envs, seed = 6, 11
    ours = gym.make_vec(env_id, num_envs=num_envs, **kwargs)
    reference = SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(num_envs)],
                              autoreset_mode=AutoresetMode.SAME_STEP)
    obs, infos = ours.reset(seed=seed)
    ref_obs, ref_infos = reference.reset(seed=seed)
    assert np.max(np.abs(obs - ref_obs)) <= AGREEMENT_TOL
    _assert_infos_agree(infos, ref_infos, "reset")
    rng = np.random.default_rng(0)
    heel_strikes = falls = resets = moving = 0
    for t in range(300):
        actions = _actions(rng, num_envs, scale)
        step, ref_step = ours.step(actions), reference.step(actions)
        assert np.max(np.abs(step[0] - ref_step[0])) <= AGREEMENT_TOL, f"obs at step {t}"
        assert np.max(np.abs(step[1] - ref_step[1])) <= AGREEMENT_TOL, f"reward at step {t}"
        assert np.array_equal(step[2], ref_step[2]) and np.array_equal(step[3], ref_step[3]), f"ends at step {t}"
        _assert_infos_agree(step[4], ref_step[4], f"step {t}")
        heel_strikes += int(step[4]["heel_strike"].sum())
        moving += int((step[4]["slip"] | (step[4]["stance_foot_pitch"] != 0.0)).sum())
        falls += int(step[2].sum())
        resets += int((step[2] | step[3]).sum())
    # The comparison went through the events it is meant to check.
    assert heel_strikes >= min_strikes and falls >= min_falls and resets > falls and moving >= min_moving


def _generic(task_name: str, **kwargs):
    """The built-in task as a class the kernels do not know: its envs call the task's methods (the reference)."""
    return type(f"Generic{task_name}", (TASKS[task_name],), {})(**kwargs)


# (task, its parameters, torque scale of the random half): each exercises the kernels' reward and success branches.
KERNEL_CASES = [
    ("Passive", {}, 1.0, {}),
    ("Walk", {}, 1.0, {}),
    ("Start", {}, 1.0, {}),
    ("Recover", {"push_interval": 0.3, "stop_probability": 0.3}, 0.2, {}),
    ("Walk", {}, 1.0, SLIDE_AND_ROLL),
]


@pytest.mark.parametrize("task, task_kwargs, scale, env_kwargs", KERNEL_CASES)
def test_the_kernels_rewards_and_infos_are_the_task_methods_bit_for_bit(task, task_kwargs, scale, env_kwargs):
    """The fused step (tasks' kernels, batch.env_outputs_row) against the generic path, which calls the task's
    methods and walker_info on arrays: the same numbers to the last bit, autoresets included."""
    num_envs, seed = 6, 3
    fused = CompassGaitVectorEnv(num_envs, max_episode_steps=120, task=TASKS[task](**task_kwargs), **env_kwargs)
    generic = CompassGaitVectorEnv(num_envs, max_episode_steps=120, task=_generic(task, **task_kwargs),
                                   **env_kwargs)
    assert fused.task.kernel_coefficients() is not None and generic.task.kernel_coefficients() is None
    fused.reset(seed=seed)
    generic.reset(seed=seed)
    rng = np.random.default_rng(1)
    ends = 0
    for t in range(250):
        actions = _actions(rng, num_envs, scale)
        ours, theirs = fused.step(actions), generic.step(actions)
        for mine, ref, what in zip(ours[:4], theirs[:4], ("obs", "reward", "terminated", "truncated")):
            assert mine.dtype == ref.dtype and np.array_equal(mine, ref, equal_nan=True), f"{what} at step {t}"
        _assert_infos_identical(ours[4], theirs[4], f"step {t}")
        ends += int((ours[2] | ours[3]).sum())
    assert ends >= 3


def _assert_infos_identical(ours: dict, reference: dict, where: str) -> None:
    assert set(ours) == set(reference), f"{where}: keys differ: {set(ours) ^ set(reference)}"
    for key, ref in reference.items():
        value = ours[key]
        if key == "final_info":
            _assert_infos_identical(value, ref, where + " final_info")
            continue
        present = reference.get("_" + key, np.ones(len(ref), dtype=bool))
        if key == "final_obs":
            assert all(np.array_equal(value[i], ref[i]) for i in np.flatnonzero(present)), where
            continue
        assert value.dtype == ref.dtype, f"{where}: {key} dtype {value.dtype} != {ref.dtype}"
        assert np.array_equal(value[present], ref[present], equal_nan=ref.dtype != object), f"{where}: {key}"


@pytest.mark.parametrize("task, task_kwargs, scale, env_kwargs", KERNEL_CASES)
def test_the_single_env_reports_what_the_task_methods_give(task, task_kwargs, scale, env_kwargs):
    """The single env's kernel path (batch.env_outputs_row on its walker) against its path through the task's
    methods and walker_info: the same reward and info, with the same Python types."""
    fused = CompassGaitEnv(task=TASKS[task](**task_kwargs), **env_kwargs)
    generic = CompassGaitEnv(task=_generic(task, **task_kwargs), **env_kwargs)
    rng = np.random.default_rng(2)
    for episode in range(3):
        _, info = fused.reset(seed=episode)
        _, ref_info = generic.reset(seed=episode)
        _assert_info_identical(info, ref_info, f"reset {episode}")
        for t in range(200):
            action = rng.uniform(-scale, scale, 3) if t % 2 else np.zeros(3)
            obs, reward, terminated, truncated, info = fused.step(action)
            ref_obs, ref_reward, ref_terminated, ref_truncated, ref_info = generic.step(action)
            assert np.array_equal(obs, ref_obs) and (terminated, truncated) == (ref_terminated, ref_truncated)
            assert type(reward) is type(ref_reward) and (reward == ref_reward or math.isnan(ref_reward))
            _assert_info_identical(info, ref_info, f"episode {episode} step {t}")
            if terminated:
                break


def _assert_info_identical(info: dict, reference: dict, where: str) -> None:
    assert list(info) == list(reference), where
    for key, ref in reference.items():
        # The methods' path leaves some numbers numpy float64 (a float subclass); the kernels' gives plain floats.
        assert type(info[key]) is (float if isinstance(ref, float) else type(ref)), f"{where}: {key}"
        if isinstance(ref, np.ndarray):
            assert np.array_equal(info[key], ref, equal_nan=True), f"{where}: {key}"
        else:
            assert info[key] == ref or (isinstance(ref, float) and math.isnan(ref)), f"{where}: {key}"


def test_a_task_with_its_own_reward_terms_is_batched_through_its_methods():
    """A task the kernels do not know, with one more reward term: the batch still follows gym.make."""
    class Posture(TASKS["Walk"]):
        def reward_terms(self, outcome):
            terms = super().reward_terms(outcome)
            terms["posture"] = -0.1 * np.abs(outcome.dx)
            return terms

    num_envs, kwargs = 5, {"max_episode_steps": 60}
    ours = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=num_envs, task=Posture(), **kwargs)
    reference = SyncVectorEnv([lambda: gym.make("biped_envs/CompassGaitWalk-v0", task=Posture(), **kwargs)
                               for _ in range(num_envs)], autoreset_mode=AutoresetMode.SAME_STEP)
    ours.reset(seed=7)
    reference.reset(seed=7)
    rng = np.random.default_rng(0)
    for t in range(130):
        actions = _actions(rng, num_envs, 1.0)
        step, ref_step = ours.step(actions), reference.step(actions)
        assert np.max(np.abs(step[1] - ref_step[1])) <= AGREEMENT_TOL, f"reward at step {t}"
        _assert_infos_agree(step[4], ref_step[4], f"step {t}")
    assert "reward_posture" in step[4]


# 600 envs: the phase and fall labels in recycled arrays too (vector._Labels.DIRECT_BELOW), over episodes long
# enough for walkers to come to rest (after 1-2 s under these torques).
@pytest.mark.parametrize("num_envs, steps, max_episode_steps", [(8, 20, 5), (600, 300, 1000)])
def test_results_the_caller_keeps_are_never_overwritten_by_later_steps(num_envs, steps, max_episode_steps):
    """The env hands a step's arrays out again only once nothing holds them (vector._Recycled)."""
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=num_envs, max_episode_steps=max_episode_steps)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    kept, kept_views = [], []
    for t in range(steps):
        step = envs.step(_actions(rng, num_envs, 1.0))
        if t % 4 == 0:  # the whole result, and a lone view of one table
            kept.append((step, copy.deepcopy(step)))
        if t % 4 == 1:
            kept_views.append((step[4]["zmp"], step[4]["zmp"].copy()))
        del step
    assert any("final_info" in held[4] for held, _ in kept)
    for held, reference in kept:
        for mine, ref in zip(held[:4], reference[:4]):
            assert np.array_equal(mine, ref)
        _assert_infos_identical(held[4], reference[4], "kept")
    for view, reference in kept_views:
        assert np.array_equal(view, reference)


def test_a_pickled_batch_steps_on_as_the_original():
    envs = gym.make_vec("biped_envs/CompassGaitRecover-v0", num_envs=4, push_interval=0.3)
    envs.reset(seed=2)
    for _ in range(3):
        envs.step(np.zeros((4, 3), dtype=np.float32))
    twin = pickle.loads(pickle.dumps(envs))
    rng = np.random.default_rng(0)
    for t in range(40):
        actions = _actions(rng, 4, 0.3)
        step, twin_step = envs.step(actions), twin.step(actions)
        for mine, theirs in zip(step[:4], twin_step[:4]):
            assert np.array_equal(mine, theirs), f"step {t}"
        _assert_infos_identical(step[4], twin_step[4], f"step {t}")


def test_a_large_batch_runs_in_chunks_on_threads_with_the_serial_loop_results(monkeypatch):
    monkeypatch.setattr(batch, "CHOOSE_THREADS", False)  # the pool, even where the calling thread alone is faster
    num_envs = 2 * batch.PARALLEL_MIN_ROWS
    envs = gym.make_vec("biped_envs/CompassGaitRecover-v0", num_envs=num_envs)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(30):  # a mix of phases: walking, at rest, just reset
        envs.step(_actions(rng, num_envs, 0.5))
    states, inputs, p = envs.unwrapped.states, envs.unwrapped._inputs, envs.unwrapped._p
    chunked, serial = states.copy(), states.copy()
    batch.step_walkers(chunked, inputs, p, 0.01, 0.01)
    batch._step_rows(serial, inputs, p, 0.01, 0.01)
    assert np.array_equal(chunked, serial, equal_nan=True) and not np.array_equal(chunked, states, equal_nan=True)


def _step_a_large_batch() -> None:
    states = np.tile(gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=1).unwrapped.states, (512, 1))
    batch.step_walkers(states, np.zeros((512, 5)), CompassGaitParams().as_array(), 0.01, 0.01)


def test_a_forked_process_steps_large_batches_on_its_own_threads():
    _step_a_large_batch()  # the parent's pool exists before the fork
    child = multiprocessing.get_context("fork").Process(target=_step_a_large_batch, daemon=True)
    child.start()
    child.join(timeout=60)
    if child.is_alive():  # deadlocked on the parent's (threadless) pool
        child.terminate()
    assert child.exitcode == 0


def test_heel_strikes_are_located_per_env_on_the_step_map():
    """Passive walkers from different states, batched: each env's post-impact states are its own step map's."""
    params = CompassGaitParams(slope=math.radians(3.0))
    stepper = analysis.compass_gait_stepper(params)
    base = np.array(THESIS_PASSIVE_STATE)
    starts = np.array([base + [d, -d, 0.0, 0.0] for d in (-0.004, 0.0, 0.003, 0.006)])
    envs = gym.make_vec("biped_envs/CompassGaitPassive-v0", num_envs=len(starts))
    envs.reset(seed=0, options={"init_state": starts})
    sections = [analysis.state_to_section(start) for start in starts]
    strikes = np.zeros(len(starts), dtype=int)
    for _ in range(300):
        _, _, terminated, _, infos = envs.step(np.zeros((len(starts), 3), dtype=np.float32))
        assert not terminated.any()
        for i in np.flatnonzero(infos["heel_strike"]):
            sections[i] = stepper(sections[i])
            assert np.allclose(analysis.state_to_section(infos["post_impact_state"][i]), sections[i], rtol=0,
                               atol=1e-11)
            strikes[i] += 1
    assert (strikes >= 4).all()


def test_an_ending_env_is_reset_in_the_same_step_with_its_terminal_data_in_final_info():
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=3, max_ankle_torque=200.0)
    envs.reset(seed=4)
    # Env 1's stance ankle torque is far beyond what its foot can hold: it falls in this step (test_analytic_envs).
    actions = np.zeros((3, 3), dtype=np.float32)
    actions[1, 1] = 1.0
    next_obs, rewards, terminated, truncated, infos = envs.step(actions)
    assert terminated.tolist() == [False, True, False] and not truncated.any()
    assert infos["_final_obs"].tolist() == [False, True, False]
    assert infos["final_obs"][0] is None and infos["final_obs"][1].shape == (8,)
    final_info = infos["final_info"]
    assert final_info["_fallen"].tolist() == [False, True, False]
    assert final_info["fallen"][1] and final_info["fall_reason"][1] == "zmp" and not final_info["is_success"][1]
    assert final_info["reward_alive"][1] == 0.0
    # The returned observation and info of env 1 are its next episode's first; its terminal reward is returned.
    assert infos["steps_taken"][1] == 0 and not infos["fallen"][1] and not infos["_reward_alive"][1]
    assert not np.array_equal(next_obs[1], infos["final_obs"][1])
    assert rewards[1] == pytest.approx(final_info["reward_speed"][1] + final_info["reward_energy"][1]
                                       + final_info["reward_ctrl"][1])
    _, _, terminated, _, infos = envs.step(np.zeros((3, 3), dtype=np.float32))
    assert not terminated[1] and infos["steps_taken"][1] == 0 and "final_obs" not in infos


def test_truncation_at_max_episode_steps_resets_every_env():
    envs = gym.make_vec("biped_envs/CompassGaitPassive-v0", num_envs=4, max_episode_steps=20)
    envs.reset(seed=0)
    for t in range(20):
        _, _, terminated, truncated, infos = envs.step(np.zeros((4, 3), dtype=np.float32))
    assert truncated.all() and not terminated.any()
    assert infos["final_info"]["is_success"].dtype == np.bool_
    assert np.all(infos["distance"] == 0.0)  # every env starts over


def test_infos_are_per_env_arrays_with_masks():
    envs = gym.make_vec("biped_envs/CompassGaitRecover-v0", num_envs=7)
    envs.reset(seed=1)
    *_, infos = envs.step(np.zeros((7, 3), dtype=np.float32))
    single = gym.make("biped_envs/CompassGaitRecover-v0")
    single.reset(seed=1)
    *_, info = single.step(np.zeros(3, dtype=np.float32))
    assert set(info) <= set(infos)
    for key, value in info.items():
        assert infos["_" + key].all() and len(infos[key]) == 7
        if isinstance(value, np.ndarray):
            assert infos[key].shape == (7, *value.shape)
        elif isinstance(value, str):
            assert infos[key].dtype == object and isinstance(infos[key][0], str)
        else:
            assert infos[key].dtype == np.asarray(value).dtype, key


def test_reset_options_set_per_env_states_and_reset_only_the_masked_envs():
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=3)
    starts = np.array([[-0.25, 0.25, 1.0, 0.2], [-0.2, 0.2, 0.0, 0.0], [-0.3, 0.3, 1.1, 0.1]])
    obs, infos = envs.reset(seed=0, options={"init_state": starts})
    assert np.array_equal(obs[:, :4], starts)
    assert infos["phase"].tolist() == ["single", "double", "single"]  # zero rates: standing on both feet
    for _ in range(5):
        stepped, *_ = envs.step(np.zeros((3, 3), dtype=np.float32))
    obs, infos = envs.reset(seed=[None, 5, None], options={"reset_mask": np.array([False, True, False])})
    assert np.array_equal(obs[[0, 2]], stepped[[0, 2]])
    single = gym.make("biped_envs/CompassGaitWalk-v0")
    assert np.array_equal(obs[1], single.reset(seed=5)[0])
    assert infos["_steps_taken"].tolist() == [False, True, False]


@pytest.mark.parametrize("kwargs, name", [
    ({"num_envs": 0}, "num_envs"),
    ({"max_episode_steps": 0}, "max_episode_steps"),
    ({"render_mode": "rgb_array"}, "render"),
    ({"hip_mass": -1.0}, "hip_mass"),
    ({"task": "Run"}, "task"),
])
def test_bad_arguments_raise_value_error_naming_them(kwargs, name):
    with pytest.raises(ValueError, match=name):
        CompassGaitVectorEnv(**kwargs)


def test_nan_actions_and_bad_init_states_raise_value_error():
    envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=2)
    with pytest.raises(ValueError, match="init_state"):
        envs.reset(seed=0, options={"init_state": np.zeros((3, 4))})
    envs.reset(seed=0)
    with pytest.raises(ValueError, match="actions"):
        envs.step(np.array([[0.0, np.nan, 0.0], [0.0, 0.0, 0.0]], dtype=np.float32))


def test_sb3_adapter_gives_terminal_observation_and_episode_info():
    venv = SB3VecEnvAdapter(gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=3, max_ankle_torque=200.0))
    venv.seed(4)
    venv.reset()
    actions = np.zeros((3, 3), dtype=np.float32)
    actions[1, 1] = 1.0
    obs, rewards, dones, infos = venv.step(actions)
    assert dones.tolist() == [False, True, False] and rewards.dtype == np.float32
    assert infos[0] == {} and infos[2] == {}
    assert infos[1]["terminal_observation"].shape == (8,) and not np.array_equal(infos[1]["terminal_observation"],
                                                                               obs[1])
    assert infos[1]["TimeLimit.truncated"] is False and infos[1]["fall_reason"] == "zmp"
    assert infos[1]["is_success"] is False
    assert infos[1]["episode"]["l"] == 1 and infos[1]["episode"]["r"] == pytest.approx(float(rewards[1]))


def test_sb3_adapter_rejects_next_step_autoreset():
    envs = SyncVectorEnv([lambda: gym.make("biped_envs/CompassGaitWalk-v0")], autoreset_mode=AutoresetMode.NEXT_STEP)
    with pytest.raises(ValueError, match="SAME_STEP"):
        SB3VecEnvAdapter(envs)


def test_ppo_learns_through_the_sb3_adapter_under_vec_monitor():
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor

    venv = VecMonitor(SB3VecEnvAdapter(gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=16)))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=256, n_epochs=2, seed=0, device="cpu")
    model.learn(2048)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) > 0 and len(model.ep_success_buffer) > 0


def test_a_kernel_runs_on_the_pool_or_alone_whichever_its_own_calls_found_faster(monkeypatch):
    """``batch._over_ranges`` times a kernel's calls both ways and keeps the faster: here, a kernel whose rows cost
    time (the threads share them) and one whose calls cost time whatever their size (one call beats many)."""
    monkeypatch.setattr(batch.config, "NUMBA_NUM_THREADS", 2)
    monkeypatch.setattr(batch, "CHOOSE_THREADS", True)
    n = 4 * batch.PARALLEL_MIN_ROWS
    calls = []

    def per_row(lo, hi):
        calls.append(hi - lo)
        time.sleep(2e-5 * (hi - lo))

    def per_call(lo, hi):
        calls.append(hi - lo)
        time.sleep(0.004)

    for kernel, pooled in ((per_row, True), (per_call, False)):
        for _ in range(2 + 4 * batch.TRIAL_BLOCK):  # the untimed first call, the trial, the call that ends it
            batch._over_ranges(kernel, n, ())
        assert batch._thread_choices[(kernel, n)].pooled == pooled
        calls.clear()
        batch._over_ranges(kernel, n, ())
        assert (max(calls) < n) == pooled and sum(calls) == n

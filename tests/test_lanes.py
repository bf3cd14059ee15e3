"""The batch's side-by-side single-support kernel (``models.lanes``) and the sines and cosines it needs
(``models.trig``): the same numbers as ``walker_step`` alone, bit for bit."""

from __future__ import annotations

import ast
import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import biped_envs  # noqa: F401
import rule_baselines
from biped_envs.models import batch, lanes
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import U_HIP, U_STANCE_ANKLE
from biped_envs.models.integrator import new_workspace
from biped_envs.models.params import CompassGaitParams
from biped_envs.models.trig import sincos
from numba import njit
from numba.core.caching import FunctionCache

ROOT = Path(__file__).resolve().parent.parent


@njit  # never cache=True in tests: see test_no_test_helper_is_cached
def _sincos_all(x, out):
    for i in range(x.shape[0]):
        out[i, 0], out[i, 1] = sincos(x[i])


def test_sincos_agrees_with_the_c_library_to_an_ulp_of_one():
    rng = np.random.default_rng(0)
    x = np.concatenate([rng.uniform(-10.0, 10.0, 1_000_000), np.linspace(-1e4, 1e4, 100_001),
                        [0.0, -0.0, 1e-300, math.pi / 4, math.pi / 2, math.pi, -3 * math.pi / 4]])
    out = np.empty((x.size, 2))
    _sincos_all(x, out)
    sin_error = np.abs(out[:, 0] - np.sin(x))
    cos_error = np.abs(out[:, 1] - np.cos(x))
    assert sin_error.max() <= 1.2e-16 and cos_error.max() <= 1.2e-16
    # Mostly the very same double: the algorithm is the C library's.
    assert np.mean(out[:, 0] == np.sin(x)) > 0.8 and np.mean(out[:, 1] == np.cos(x)) > 0.8
    assert out[-5, 0] == 1e-300 and out[-3, 0] == 1.0  # a tiny angle, and pi/2
    assert abs(out[-3, 1] - np.cos(math.pi / 2)) < 1e-30  # the reduction keeps 2^-100 of pi/2


def test_sincos_of_a_non_finite_or_huge_angle_is_nan():
    out = np.empty((5, 2))
    _sincos_all(np.array([math.nan, math.inf, -math.inf, 1.01e6, -1e300]), out)
    assert np.isnan(out).all()
    _sincos_all(np.array([1e6, -1e6, 0.0, 0.0, 0.0]), out)
    assert np.allclose(out[:2], [[math.sin(1e6), math.cos(1e6)], [-math.sin(1e6), math.cos(1e6)]], rtol=0, atol=1e-16)


@njit  # never cache=True in tests: see test_no_test_helper_is_cached
def _step_blocks(S, U, p, dt, max_substep):
    """``batch._step_rows``, counting the rows the blocks stepped side by side."""
    ws, W = new_workspace(), lanes.new_block()
    done = 0
    for lo in range(0, S.shape[0], lanes.LANES):
        hi = min(lo + lanes.LANES, S.shape[0])
        lanes.step_rows(S, U, lo, hi, p, dt, max_substep, ws, W)
        for j in range(lo, hi):
            done += lanes.lane_of_row(W, j - lo) >= 0
    return done


@pytest.fixture(scope="module")
def recorded_batch():
    return _recorded_batch()


def _recorded_batch(num_envs=500, steps=150, seed=0):
    """Walker states and inputs from rollouts in every phase: the thesis rule starting from rest and riding out
    pushes (push-off, heel strikes, stops), random torques (falls), fresh resets."""
    envs = gym.make_vec("biped_envs/CompassGaitRecover-v0", num_envs=num_envs, push_interval=0.3)
    rule = rule_baselines.make("thesis", gym.make("biped_envs/CompassGaitRecover-v0"))
    obs, _ = envs.reset(seed=seed)
    rng = np.random.default_rng(seed)
    state, start = None, np.ones(num_envs, dtype=bool)
    states, inputs = [], []
    for _ in range(steps):
        actions, state = rule.predict(obs, state=state, episode_start=start)
        actions[num_envs // 2:] = rng.uniform(-1.0, 1.0, (num_envs - num_envs // 2, 3))
        obs, _, terminated, truncated, _ = envs.step(actions.astype(np.float32))
        start = terminated | truncated
        states.append(envs.unwrapped.states.copy())
        inputs.append(envs.unwrapped._inputs.copy())
    return np.concatenate(states), np.concatenate(inputs)


def test_with_sliding_and_rolling_feet_the_blocks_still_step_what_walker_step_alone_does_bit_for_bit(recorded_batch):
    """The blocks take only plain single-support steps; the walkers whose feet start to slide or roll, and those
    already doing so, are left to walker_step."""
    S, U = recorded_batch
    p = CompassGaitParams(foot_contact="slide_and_roll").as_array()
    alone, side_by_side = S.copy(), S.copy()
    for _ in range(3):
        batch._step_rows_one_by_one(alone, U, p, 0.01, 0.01)
        _step_blocks(side_by_side, U, p, 0.01, 0.01)
    assert np.array_equal(alone, side_by_side, equal_nan=True)
    assert (alone[:, wk.MODE] == wk.MOVING).sum() > 50


@pytest.mark.parametrize("dt, max_substep", [(0.01, 0.01), (0.004, 0.01), (0.02, 0.01)])
def test_walkers_stepped_side_by_side_are_those_stepped_alone_bit_for_bit(dt, max_substep, recorded_batch):
    S, U = recorded_batch
    p = CompassGaitParams().as_array()
    alone, side_by_side = S.copy(), S.copy()
    batch._step_rows_one_by_one(alone, U, p, dt, max_substep)
    done = _step_blocks(side_by_side, U, p, dt, max_substep)
    assert np.array_equal(alone, side_by_side, equal_nan=True)
    single = S[:, wk.MODE] == wk.SINGLE
    if dt <= max_substep:  # most single-support steps take the fast path, and the events do not
        assert 0.8 * single.sum() < done < single.sum()
        assert alone[:, wk.HEEL_STRUCK].sum() > 0 and (alone[:, wk.MODE] == wk.FALLEN).sum() > (
            S[:, wk.MODE] == wk.FALLEN).sum()
    else:  # two substeps: every walker goes the scalar way
        assert done == 0


def test_a_walker_that_diverges_in_a_block_is_left_to_walker_step():
    S, U = _recorded_batch(num_envs=64, steps=1)
    p = CompassGaitParams().as_array()
    U[:, U_HIP] = U[:, U_STANCE_ANKLE] = 1e300  # overflow within the step
    alone, side_by_side = S.copy(), S.copy()
    batch._step_rows_one_by_one(alone, U, p, 0.01, 0.01)
    assert _step_blocks(side_by_side, U, p, 0.01, 0.01) == 0
    assert np.array_equal(alone, side_by_side, equal_nan=True)


@njit  # never cache=True in tests: see test_no_test_helper_is_cached
def _readouts_both_ways(S, U, p, dt, max_substep, from_lanes, alone):
    ws, W = new_workspace(), lanes.new_block()
    for lo in range(0, S.shape[0], lanes.LANES):
        hi = min(lo + lanes.LANES, S.shape[0])
        lanes.step_rows(S, U, lo, hi, p, dt, max_substep, ws, W)
        for j in range(lo, hi):
            batch.walker_readout_ws(S[j], U[j], p, alone[j], ws)
            batch._readout_after_block(W, j - lo, S[j], U[j], p, from_lanes[j], ws)


def test_the_readout_from_a_block_is_the_readout_of_the_walker_bit_for_bit(recorded_batch):
    S, U = recorded_batch
    S = S.copy()
    from_lanes, alone = np.full((len(S), batch.N_READOUT), np.nan), np.empty((len(S), batch.N_READOUT))
    _readouts_both_ways(S, U, CompassGaitParams().as_array(), 0.01, 0.01, from_lanes, alone)
    assert np.array_equal(from_lanes, alone)
    assert 0.0 < alone[:, batch.ZMP_IN_SUPPORT].mean() < 1.0  # both sides of the foot's edge occur


_COMPILERS = {"njit", "jit", "vectorize", "guvectorize", "cfunc", "generated_jit"}


def test_no_test_helper_is_cached():
    """A helper compiled here links in the package's kernels; cached, it would keep their old machine code after
    they change (numba checks only the time stamp of the helper's own file), and the package's stale-cache check
    covers its own cache only. So no test caches what it compiles: each session compiles its helpers afresh
    (seconds: the kernels they call come from the package's cache)."""
    assert not isinstance(_step_blocks._cache, FunctionCache)  # what the check below looks for is what caches
    cached = []
    for path in sorted((ROOT / "tests").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            name = getattr(node, "func", None)
            name = getattr(name, "attr", getattr(name, "id", ""))
            if isinstance(node, ast.Call) and name in _COMPILERS and any(
                    k.arg == "cache" and not (isinstance(k.value, ast.Constant) and k.value.value is False)
                    for k in node.keywords):
                cached.append(f"{path.name}:{node.lineno}")
    assert not cached, f"numba cache=... in tests: {cached}"

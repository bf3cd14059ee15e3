"""Batches of walkers: ``walker_step`` over the rows of a 2-D walker array, on every core, and the walker's readout.

A batch is ``S[n, N_WALKER]`` (each row a walker array of ``biped_envs.models.walker``) with inputs ``U[n, N_INPUT]``
held over the control step; every walker shares the parameters ``p``. The rows are independent, so each row meets
its own hybrid events exactly as ``walker_step`` alone would. The rows go in blocks of ``lanes.LANES``: the block's
walkers whose step is one plain single-support substep are advanced side by side in vector instructions
(``models.lanes``: the same operations, so the same numbers bit for bit), the others by ``walker_step`` one at a
time. That is how the single env, which calls ``walker_step``, and the batched env share one implementation of the
physics.

Parallelism: the rows are cut into a few chunks per thread and each chunk runs the serial numba loop with the GIL
released, on the calling thread and a pool of ``NUMBA_NUM_THREADS`` − 1 Python threads (numba's setting: the CPU
count unless the environment variable says otherwise). Not numba's ``prange``: its threading layers give each thread an equal share up front, so
one thread that has to wait for a core holds up the whole step, and the OpenMP layer spins meanwhile; on this
project's shared 2-core machine a ``prange`` step ran 4x slower than the serial loop whenever another job held a
core. Chunks taken from a queue go to whichever thread is free.

The readout is what an env reports about a walker after a step, computed by the kernels so that both envs read the
same numbers: the observation (``N_OBS`` columns, the layout of ``CompassGaitEnv``'s observation space), the hip's
position and velocity along the ground, and the centre of pressure (``walker.contact_summary``).

An env step (``step_envs``) goes further, in the same pass over the rows: the inputs from the actions, the step, the
readout, then the task's reward terms (``rewards.kernel_reward_terms``), the episode end and every number of the
``info`` contract (``env_outputs_row``), into output tables (``new_outputs``) with one row per quantity and one
column per env, so that each ``info`` entry of a batch is a contiguous array. The single env calls
``env_outputs_row`` on its one walker: both envs compute their rewards and infos with the same function.
"""

from __future__ import annotations

import math
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from itertools import pairwise

import numpy as np
from numba import config, njit

from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DFOOT_X,
    DTH_ST,
    DTH_SW,
    FRICTION_LOSS,
    TH_ST,
    TH_SW,
    U_HIP,
    U_PUSH_X,
    U_STANCE_ANKLE,
    U_TRAILING_ANKLE,
    WORK,
    ankle_kinematics,
)
from biped_envs.models.integrator import new_workspace
from biped_envs.models.lanes import LANES, lane_end_state, lane_of_row, new_block, step_rows
from biped_envs.models.params import LEG_LENGTH
from biped_envs.models.rewards import K_WEIGHT_LENGTH, kernel_is_success, kernel_reward_terms
from biped_envs.models.trig import sincos

# Columns of the readout: the observation first.
N_OBS = 8
HIP_X = 8  # hip position along the ground (m)
HIP_VX = 9  # hip velocity along the ground (m/s)
ZMP = 10  # centre of pressure relative to the stance ankle (m)
ZMP_IN_SUPPORT = 11  # 1.0 if it lies inside the support polygon
N_READOUT = 12


@njit(cache=True)
def walker_readout(s, u, p, out):
    """Fill ``out`` (``N_READOUT``) with the readout of the walker array ``s`` under the last inputs ``u``."""
    walker_readout_ws(s, u, p, out, new_workspace())


@njit(cache=True, _nrt=False)
def walker_readout_ws(s, u, p, out, ws):
    """``walker_readout`` with the scratch ``ws`` (``integrator.new_workspace``)."""
    sin_st, cos_st = sincos(s[TH_ST])
    zmp, inside = wk.contact_summary_ws(s, u, p, ws)
    _fill_readout(s, p, sin_st, cos_st, zmp, inside, out)
    if s[wk.MODE] == wk.MOVING:  # the stance ankle has moved from where the stance position says
        ax, _, vx, _ = ankle_kinematics(s, p)
        out[HIP_X] += ax
        out[HIP_VX] += vx


@njit(cache=True, _nrt=False)
def single_support_readout(s, u, p, out, sin_st, cos_st, normal_force):
    """``walker_readout`` of a walker in single support from the sine and cosine of its stance angle and its stance
    foot's normal force, as ``lanes.step_block`` leaves them: the same numbers without computing them again."""
    zmp, inside = wk.single_support_zmp(normal_force, u[U_STANCE_ANKLE], p)
    _fill_readout(s, p, sin_st, cos_st, zmp, inside, out)


@njit(cache=True, inline='always')
def _readout_after_block(W, offset, s, u, p, out, ws):
    """``walker_readout_ws`` of the row at ``offset`` in the block ``lanes.step_rows`` just stepped in ``W``:
    from the block's own end-of-step values where a lane stepped it."""
    lane = lane_of_row(W, offset)
    if lane >= 0:
        sin_st, cos_st, normal_force = lane_end_state(W, lane)
        single_support_readout(s, u, p, out, sin_st, cos_st, normal_force)
    else:
        walker_readout_ws(s, u, p, out, ws)


@njit(cache=True, inline='always')
def _fill_readout(s, p, sin_st, cos_st, zmp, inside, out):
    mode = s[wk.MODE]
    out[0] = s[TH_ST]
    out[1] = s[TH_SW]
    out[2] = s[DTH_ST]
    out[3] = s[DTH_SW]
    out[4] = s[BETA]
    out[5] = s[DBETA]
    out[6] = 1.0 if mode == wk.REST or mode == wk.PUSH_OFF else 0.0
    out[7] = 1.0 if mode == wk.PUSH_OFF else 0.0
    L = p[LEG_LENGTH]
    out[HIP_X] = s[wk.STANCE_X] + L * sin_st
    out[HIP_VX] = L * cos_st * s[DTH_ST]
    out[ZMP] = zmp
    out[ZMP_IN_SUPPORT] = 1.0 if inside else 0.0


# Rows of the output tables (``new_outputs``): floats ``F``, booleans ``B``, integers ``I``; and ``P``, the
# post-impact states (n × 4).
F_REWARD = 0
F_X_POSITION = 1
F_X_VELOCITY = 2
F_DISTANCE = 3
F_ZMP = 4
F_POSITIVE_WORK = 5
F_COT = 6
F_SLIP_DISTANCE = 7  # distance the stance feet slid since reset (m)
F_SLIP_VELOCITY = 8  # the stance foot's slip velocity now (m/s)
F_STANCE_FOOT_PITCH = 9  # the stance foot's pitch, heel raised > 0 (rad; rolling in single support)
F_REAR_FOOT_PITCH = 10  # the rear foot's pitch about its toe (rad; four-bar double support)
F_FRICTION_WORK = 11  # work friction has dissipated at sliding feet since reset (J)
F_TERMS = 12  # the last rows: the task's reward terms (rewards.kernel_reward_terms), 0 where an env was just reset
N_TERMS = 4  # those of the kernels; a task they do not know has its own number (vector env, generic path)
B_TERMINATED = 0
B_HEEL_STRIKE = 1
B_ZMP_IN_SUPPORT = 2
B_SLIP = 3
B_FALLEN = 4
B_SUCCESS = 5
N_B = 6
I_STEPS = 0
I_MODE = 1
I_FALL_REASON = 2
N_I = 3


# Each row of a batch's tables is padded past its n entries: rows whose starts lie a multiple of 4 KiB apart share L1
# cache sets, and a kernel that writes one column of twenty such rows at a time evicts its own lines (4096 envs, the
# outputs of every row, serial: 224-244 us unpadded, 106-111 us padded).
ROW_PAD_BYTES = 128


def new_outputs(n: int | None, fill=np.empty, n_terms: int = N_TERMS):
    """Output tables ``(F, B, I, P)`` for ``n`` envs (columns), made by ``fill`` (``np.empty`` or ``np.zeros``),
    with ``n_terms`` reward terms; a 1-D set (one env) for ``n`` None. A batch's ``F``, ``B`` and ``I`` rows are
    longer than ``n`` (``ROW_PAD_BYTES``): ``columns`` cuts them to the envs."""
    if n is None:
        return (fill(F_TERMS + n_terms), fill(N_B, dtype=np.bool_), fill(N_I, dtype=np.int64), fill(4))
    pad = ROW_PAD_BYTES // 8
    return (fill((F_TERMS + n_terms, n + pad)), fill((N_B, n + ROW_PAD_BYTES), dtype=np.bool_),
            fill((N_I, n + pad), dtype=np.int64), fill((n, 4)))


def columns(outputs):
    """The output tables cut to their envs' columns (views; a 1-D set as it is)."""
    F, B, I, P = outputs
    if F.ndim == 1:
        return outputs
    n = P.shape[0]
    return F[:, :n], B[:, :n], I[:, :n], P


@njit(cache=True, nogil=True, _nrt=False)
def env_outputs_row(s, r, a, x_before, work_before, duration, start_x, with_terms, c, p, dt, f, b, i, post_impact):
    """What an env returns and reports after its walker ``s`` (readout ``r``) made a control step under the
    clipped action ``a``: into ``f``, ``b``, ``i`` (one column of the output tables) and ``post_impact`` (4).

    ``x_before`` and ``work_before``: the hip position and the work before the step; ``duration``: the episode time
    after it; ``start_x``: the hip position at reset; ``c``: ``task.kernel_coefficients()``. Without ``with_terms``
    (an env just reset) the reward terms are 0 and the reward and ``terminated`` are left as they are. The same
    operations as ``compass_gait.walker_info`` and the task's methods, in the same order.
    """
    mode = s[wk.MODE]
    fallen = mode == wk.FALLEN
    if with_terms:
        progress, alive, energy, ctrl = kernel_reward_terms(c, r[HIP_X] - x_before, dt, s[WORK] - work_before,
                                                            a[0], a[1], a[2], fallen)
        f[F_REWARD] = 0.0 + progress + alive + energy + ctrl  # sum() of the terms, from 0
        b[B_TERMINATED] = fallen
    else:
        progress = alive = energy = ctrl = 0.0
    f[F_TERMS] = progress
    f[F_TERMS + 1] = alive
    f[F_TERMS + 2] = energy
    f[F_TERMS + 3] = ctrl
    distance = r[HIP_X] - start_x
    work = s[WORK]
    f[F_X_POSITION] = r[HIP_X]
    f[F_X_VELOCITY] = r[HIP_VX]
    f[F_DISTANCE] = distance
    f[F_ZMP] = r[ZMP]
    f[F_POSITIVE_WORK] = work
    f[F_COT] = _cost_of_transport(work, distance, c[K_WEIGHT_LENGTH] / p[LEG_LENGTH])
    foot_outputs(s, f)
    b[B_HEEL_STRIKE] = s[wk.HEEL_STRUCK] != 0.0
    b[B_ZMP_IN_SUPPORT] = r[ZMP_IN_SUPPORT] != 0.0
    b[B_SLIP] = s[wk.SLIPPED] != 0.0
    b[B_FALLEN] = fallen
    b[B_SUCCESS] = kernel_is_success(c, fallen, s[wk.STEPS], mode == wk.REST, distance, duration)
    i[I_STEPS] = int(s[wk.STEPS])
    i[I_MODE] = int(mode)
    i[I_FALL_REASON] = int(s[wk.FALL_REASON])
    for k in range(4):
        post_impact[k] = s[wk.POST_IMPACT + k]


@njit(cache=True, nogil=True, _nrt=False)
def foot_outputs(s, f):
    """The feet's entries of the ``info`` (``F_SLIP_DISTANCE`` .. ``F_FRICTION_WORK``) of the walker ``s`` into
    ``f``."""
    mode = s[wk.MODE]
    f[F_SLIP_DISTANCE] = wk.slip_distance(s)
    f[F_SLIP_VELOCITY] = s[DFOOT_X] if mode == wk.MOVING or mode == wk.PUSH_OFF else 0.0  # the front foot's
    f[F_STANCE_FOOT_PITCH] = s[BETA] if mode == wk.MOVING else 0.0
    f[F_REAR_FOOT_PITCH] = s[BETA] if mode == wk.PUSH_OFF else 0.0
    f[F_FRICTION_WORK] = s[FRICTION_LOSS]


@njit(cache=True, nogil=True, _nrt=False)
def start_walker_row(s, gait, half_angle, from_gait):
    """Fill the walker array ``s`` with the start of an episode: the post-impact ``gait`` state ``(θ_st, θ_sw,
    θ̇_st, θ̇_sw)`` if ``from_gait`` (single support, or standing at rest on both feet when both rates are zero and
    θ_sw = −θ_st), else standing at rest with each leg ``half_angle`` from the normal."""
    for k in range(s.shape[0]):
        s[k] = 0.0
    if from_gait:
        s[TH_ST] = gait[0]
        s[TH_SW] = gait[1]
        s[DTH_ST] = gait[2]
        s[DTH_SW] = gait[3]
        at_rest = gait[2] == 0.0 and gait[3] == 0.0 and gait[1] == -gait[0]
        s[wk.MODE] = wk.REST if at_rest else wk.SINGLE
    else:
        s[TH_ST] = -half_angle
        s[TH_SW] = half_angle
        s[wk.MODE] = wk.REST
    # Before the first heel strike the "last post-impact state" is the start.
    s[wk.POST_IMPACT] = s[TH_ST]
    s[wk.POST_IMPACT + 1] = s[TH_SW]
    s[wk.POST_IMPACT + 2] = s[DTH_ST]
    s[wk.POST_IMPACT + 3] = s[DTH_SW]


@njit(cache=True, nogil=True, _nrt=False)
def _cost_of_transport(work, distance, weight):
    """``compass_gait.cost_of_transport`` of one env."""
    if distance > 0.0:
        return work / (weight * distance)
    return 0.0 if work == 0.0 else math.inf


# Below this many rows a batch runs on the calling thread: handing chunks to the pool costs more than the rows.
PARALLEL_MIN_ROWS = 256
CHUNKS_PER_THREAD = 4
# Above it the pool does not always pay either: on this project's 2-core machine the env-step kernel at 4096 rows
# ran faster on the calling thread alone, at 16384 faster on both (``python -m bench.vector`` with
# NUMBA_NUM_THREADS=1 and 2). So every kernel times its own calls at each batch size both ways now and then and
# takes the faster way until the next trial (``_ThreadChoice``). The numbers are the same either way: the rows are
# independent.
CHOOSE_THREADS = True  # False: always the pool above PARALLEL_MIN_ROWS (the benchmarks that time the pool itself)
TRIAL_BLOCK = 8  # consecutive calls each way in a trial, twice each way
CALLS_PER_TRIAL = 2000  # a trial every so many calls, so that the choice follows the machine's load
# The pool must be this much faster to be chosen: it keeps every core busy (1.6-1.8 cores for a 1.0-1.1x gain at
# 4096 rows here, ``python -m bench.micro``), cores the caller's own work (a learner's network) may want.
POOL_MARGIN = 0.1


class _ThreadChoice:
    """Serial or pooled, for one kernel at one batch size: the faster in the last trial.

    A trial runs blocks of ``TRIAL_BLOCK`` calls each way, alternately, and times each call from its start to the
    start of the next one: what a step of the caller's loop costs with the kernel run that way, including whatever
    the way costs the caller's own work in between. The pool is chosen if its median is ``POOL_MARGIN`` lower."""

    def __init__(self) -> None:
        self.calls = 0
        self.pooled = True
        self.periods: tuple[list[float], list[float]] = ([], [])  # serial, pooled
        self.last: tuple[int, float] | None = None  # (way, start) of the last timed call

    def run(self, serial, pooled) -> None:
        now = time.perf_counter()
        if self.last is not None:
            way, start = self.last
            self.periods[way].append(now - start)
            self.last = None
            if len(self.periods[0]) + len(self.periods[1]) == 4 * TRIAL_BLOCK:
                serial_period, pooled_period = (float(np.median(periods)) for periods in self.periods)
                self.pooled = pooled_period < (1.0 - POOL_MARGIN) * serial_period
                self.periods = ([], [])
        # Call 0 is not timed: it may compile the kernel.
        phase = (self.calls - 1) % CALLS_PER_TRIAL if self.calls else -1
        self.calls += 1
        if 0 <= phase < 4 * TRIAL_BLOCK:
            way = (phase // TRIAL_BLOCK) % 2
            self.last = (way, now)
        else:
            way = 1 if self.pooled else 0
        (pooled if way else serial)()


_thread_choices: dict[tuple, _ThreadChoice] = {}

_pool: ThreadPoolExecutor | None = None


def _forget_pool() -> None:
    """A forked child inherits the pool object but not its threads: it must start its own."""
    global _pool
    _pool = None


os.register_at_fork(after_in_child=_forget_pool)


def step_walkers(S, U, p, dt, max_substep, R=None):
    """``walker_step`` on every row of ``S`` (in place) under the inputs of the same row of ``U``; with ``R``
    (``n × N_READOUT``) also the readout of each row after its step, in the same pass."""
    if R is None:
        _in_chunks(_step_rows, (S, U), (p, dt, max_substep))
    else:
        _in_chunks(_step_read_rows, (S, U, R), (p, dt, max_substep))


def step_envs(S, U, R, O, A, push, torque_scale, before, time, start_x, out, c, p, dt, max_substep):
    """One env step of every row, in one pass: the inputs ``U`` from the clipped actions ``A`` (n × 3) times
    ``torque_scale`` and the hip pushes ``push`` (n), ``walker_step`` of ``S``, its readout into ``R`` and its
    observation into ``O`` (n × ``N_OBS``), and the outputs (``env_outputs_row``) into the tables ``out``
    (``new_outputs``); the hip position and the work before the step go to ``before`` (n × 2). ``time``: each
    env's episode time after the step; ``c``: ``task.kernel_coefficients()``."""
    F, B, I, P = out
    _over_ranges(_step_env_rows, S.shape[0],
                 (S, U, R, O, A, push, torque_scale, before, time, start_x, F, B, I, P, c, p, dt, max_substep))


def start_envs(rows, gait, half_angle, from_gait, S, U, R, O, time, start_x, p):
    """Start new episodes in the envs ``rows`` (indices): walker ``S`` from ``start_walker_row`` (``gait``
    ``(m, 4)`` or ``half_angle`` ``(m,)``, one per row), inputs ``U`` and episode time zero, the readout ``R``,
    the observation ``O`` and the hip's start position ``start_x``."""
    _start_rows(np.asarray(rows, dtype=np.intp), gait, half_angle, from_gait, S, U, R, O, time, start_x, p)


def env_outputs(rows, with_terms, S, R, A, before, time, start_x, out, c, p, dt):
    """``env_outputs_row`` of the envs ``rows`` (indices) into their columns of ``out``, after a step
    (``with_terms``, ``A`` and ``before`` as ``step_envs`` left them) or a reset."""
    F, B, I, P = out
    _outputs_at(np.asarray(rows, dtype=np.intp), with_terms, S, R, A, before, time, start_x, F, B, I, P, c, p, dt)


def _in_chunks(kernel, rows: tuple[np.ndarray, ...], shared: tuple) -> None:
    """``kernel(*rows, *shared)`` over chunks of the rows (``_over_ranges``)."""
    def on_range(lo, hi, *_):
        kernel(*(array[lo:hi] for array in rows), *shared)

    _over_ranges(on_range, rows[0].shape[0], (), key=kernel)


def _over_ranges(kernel, n: int, args: tuple, key=None) -> None:
    """``kernel(lo, hi, *args)`` over ranges of the ``n`` rows: on the calling thread alone for a small batch,
    else on the pool's threads and the calling thread, or on the calling thread alone where that was faster in the
    last trial (``_ThreadChoice``; ``key`` names the kernel, ``kernel`` itself by default)."""
    if n < PARALLEL_MIN_ROWS or config.NUMBA_NUM_THREADS == 1:
        kernel(0, n, *args)
        return
    if not CHOOSE_THREADS:
        _on_pool(kernel, n, args)
        return
    choice = _thread_choices.setdefault((kernel if key is None else key, n), _ThreadChoice())
    choice.run(lambda: kernel(0, n, *args), lambda: _on_pool(kernel, n, args))


def _on_pool(kernel, n: int, args: tuple) -> None:
    """``kernel(lo, hi, *args)`` over ranges of the ``n`` rows on the pool's threads and the calling thread: each
    takes the next range when it is free, so the caller works instead of waiting."""
    global _pool
    threads = config.NUMBA_NUM_THREADS
    if _pool is None:
        _pool = ThreadPoolExecutor(threads - 1, thread_name_prefix="biped_envs-batch")
    bounds = np.linspace(0, n, threads * CHUNKS_PER_THREAD + 1).astype(np.intp).tolist()
    chunks = iter(list(pairwise(bounds)))
    lock = threading.Lock()

    def work() -> None:
        while True:
            with lock:
                chunk = next(chunks, None)
            if chunk is None:
                return
            kernel(*chunk, *args)

    helpers = [_pool.submit(work) for _ in range(threads - 1)]
    work()
    for helper in helpers:
        helper.result()


@njit(nogil=True, cache=True)
def _step_rows(S, U, p, dt, max_substep):
    _step_rows_ws(S, U, p, dt, max_substep, new_workspace(), new_block())


@njit(nogil=True, cache=True, _nrt=False)
def _step_rows_ws(S, U, p, dt, max_substep, ws, W):
    for lo in range(0, S.shape[0], LANES):
        step_rows(S, U, lo, min(lo + LANES, S.shape[0]), p, dt, max_substep, ws, W)


@njit(nogil=True, cache=True)
def _step_rows_one_by_one(S, U, p, dt, max_substep):
    """``_step_rows`` without the side-by-side blocks: ``walker_step`` on each row. The reference the blocks must
    equal bit for bit (tests/test_lanes.py) and the baseline of their speed-up (``bench.micro``)."""
    ws = new_workspace()
    for j in range(S.shape[0]):
        wk.walker_step_ws(S[j], U[j], p, dt, max_substep, ws)


@njit(nogil=True, cache=True)
def _step_read_rows(S, U, R, p, dt, max_substep):
    _step_read_rows_ws(S, U, R, p, dt, max_substep, new_workspace(), new_block())


@njit(nogil=True, cache=True, _nrt=False)
def _step_read_rows_ws(S, U, R, p, dt, max_substep, ws, W):
    for lo in range(0, S.shape[0], LANES):
        hi = min(lo + LANES, S.shape[0])
        step_rows(S, U, lo, hi, p, dt, max_substep, ws, W)
        for i in range(lo, hi):
            _readout_after_block(W, i - lo, S[i], U[i], p, R[i], ws)


@njit(nogil=True, cache=True)
def _read_rows(S, U, R, p):
    _read_rows_ws(S, U, R, p, new_workspace())


@njit(nogil=True, cache=True, _nrt=False)
def _read_rows_ws(S, U, R, p, ws):
    for i in range(S.shape[0]):
        walker_readout_ws(S[i], U[i], p, R[i], ws)


@njit(nogil=True, cache=True)
def _step_env_rows(lo, hi, S, U, R, O, A, push, scale, before, time, start_x, F, B, I, P, c, p, dt, max_substep):
    _step_env_rows_ws(lo, hi, S, U, R, O, A, push, scale, before, time, start_x, F, B, I, P, c, p, dt, max_substep,
                      new_workspace(), new_block())


@njit(nogil=True, cache=True, _nrt=False)
def _step_env_rows_ws(lo, hi, S, U, R, O, A, push, scale, before, time, start_x, F, B, I, P, c, p, dt, max_substep,
                      ws, W):
    for block_lo in range(lo, hi, LANES):
        block_hi = min(block_lo + LANES, hi)
        for j in range(block_lo, block_hi):
            u, a = U[j], A[j]
            u[U_HIP] = a[0] * scale[0]
            u[U_STANCE_ANKLE] = a[1] * scale[1]
            u[U_TRAILING_ANKLE] = a[2] * scale[2]
            u[U_PUSH_X] = push[j]
            before[j, 0] = R[j, HIP_X]
            before[j, 1] = S[j, WORK]
        step_rows(S, U, block_lo, block_hi, p, dt, max_substep, ws, W)
        for j in range(block_lo, block_hi):
            s, u, r = S[j], U[j], R[j]
            _readout_after_block(W, j - block_lo, s, u, p, r, ws)
            for k in range(N_OBS):
                O[j, k] = r[k]
            env_outputs_row(s, r, A[j], before[j, 0], before[j, 1], time[j], start_x[j], True, c, p, dt, F[:, j],
                            B[:, j], I[:, j], P[j])


@njit(nogil=True, cache=True, _nrt=False)
def _outputs_at(rows, with_terms, S, R, A, before, time, start_x, F, B, I, P, c, p, dt):
    for j in rows:
        env_outputs_row(S[j], R[j], A[j], before[j, 0], before[j, 1], time[j], start_x[j], with_terms, c, p, dt,
                        F[:, j], B[:, j], I[:, j], P[j])


@njit(nogil=True, cache=True)
def _start_rows(rows, gait, half_angle, from_gait, S, U, R, O, time, start_x, p):
    _start_rows_ws(rows, gait, half_angle, from_gait, S, U, R, O, time, start_x, p, new_workspace())


@njit(nogil=True, cache=True, _nrt=False)
def _start_rows_ws(rows, gait, half_angle, from_gait, S, U, R, O, time, start_x, p, ws):
    for k in range(rows.shape[0]):
        j = rows[k]
        start_walker_row(S[j], gait[k], half_angle[k], from_gait)
        for m in range(U.shape[1]):
            U[j, m] = 0.0
        time[j] = 0.0
        walker_readout_ws(S[j], U[j], p, R[j], ws)
        start_x[j] = R[j, HIP_X]
        for m in range(N_OBS):
            O[j, m] = R[j, m]


@njit(nogil=True, cache=True, _nrt=False)
def clip_actions(actions, out):
    """``actions`` (n × 3, any float type) clipped to [-1, 1] into ``out`` (float64); False, and ``out``
    unfinished, if one is not finite."""
    for j in range(actions.shape[0]):
        for k in range(3):
            if not math.isfinite(actions[j, k]):
                return False
    for j in range(actions.shape[0]):
        for k in range(3):
            a = np.float64(actions[j, k])
            out[j, k] = -1.0 if a < -1.0 else (1.0 if a > 1.0 else a)
    return True

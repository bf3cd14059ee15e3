"""Batches of walkers: ``walker_step`` over the rows of a 2-D walker array, on every core, and the walker's readout.

A batch is ``S[n, N_WALKER]`` (each row a walker array of ``biped_envs.models.walker``) with inputs ``U[n, N_INPUT]``
held over the control step; every walker shares the parameters ``p``. The rows are independent, so each row meets
its own hybrid events exactly as ``walker_step`` alone would: a batch of one and ``walker_step`` are the same code,
which is how the single env and the batched env share one implementation of the physics.

Parallelism: the rows are cut into a few chunks per thread and each chunk runs the serial numba loop with the GIL
released, on the calling thread and a pool of ``NUMBA_NUM_THREADS`` − 1 Python threads (numba's setting: the CPU
count unless the environment variable says otherwise). Not numba's ``prange``: its threading layers give each thread an equal share up front, so
one thread that has to wait for a core holds up the whole step, and the OpenMP layer spins meanwhile; on this
project's shared 2-core machine a ``prange`` step ran 4x slower than the serial loop whenever another job held a
core. Chunks taken from a queue go to whichever thread is free.

The readout is what an env reports about a walker after a step, computed by the kernels so that both envs read the
same numbers: the observation (``N_OBS`` columns, the layout of ``CompassGaitEnv``'s observation space), the hip's
position and velocity along the ground, and the centre of pressure (``walker.contact_summary``).
"""

from __future__ import annotations

import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from itertools import pairwise

import numpy as np
from numba import config, njit

from biped_envs.models import walker as wk
from biped_envs.models.integrator import new_workspace
from biped_envs.models.compass_gait import BETA, DBETA, DTH_ST, DTH_SW, TH_ST, TH_SW
from biped_envs.models.params import LEG_LENGTH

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
    out[HIP_X] = s[wk.STANCE_X] + L * math.sin(s[TH_ST])
    out[HIP_VX] = L * math.cos(s[TH_ST]) * s[DTH_ST]
    zmp, inside = wk.contact_summary_ws(s, u, p, ws)
    out[ZMP] = zmp
    out[ZMP_IN_SUPPORT] = 1.0 if inside else 0.0


# Below this many rows a batch runs on the calling thread: handing chunks to the pool costs more than the rows.
PARALLEL_MIN_ROWS = 256
CHUNKS_PER_THREAD = 4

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


def read_walkers(S, U, p, R):
    """``walker_readout`` of every row of ``S`` into the same row of ``R`` (``n × N_READOUT``)."""
    _in_chunks(_read_rows, (S, U, R), (p,))


def _in_chunks(kernel, rows: tuple[np.ndarray, ...], shared: tuple) -> None:
    """``kernel(*rows, *shared)`` over chunks of the rows, on the pool's threads and the calling thread when the
    batch is large: each takes the next chunk when it is free, so the caller works instead of waiting."""
    global _pool
    n, threads = rows[0].shape[0], config.NUMBA_NUM_THREADS
    if n < PARALLEL_MIN_ROWS or threads == 1:
        kernel(*rows, *shared)
        return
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
            lo, hi = chunk
            kernel(*(array[lo:hi] for array in rows), *shared)

    helpers = [_pool.submit(work) for _ in range(threads - 1)]
    work()
    for helper in helpers:
        helper.result()


@njit(nogil=True, cache=True)
def _step_rows(S, U, p, dt, max_substep):
    _step_rows_ws(S, U, p, dt, max_substep, new_workspace())


@njit(nogil=True, cache=True, _nrt=False)
def _step_rows_ws(S, U, p, dt, max_substep, ws):
    for i in range(S.shape[0]):
        wk.walker_step_ws(S[i], U[i], p, dt, max_substep, ws)


@njit(nogil=True, cache=True)
def _step_read_rows(S, U, R, p, dt, max_substep):
    _step_read_rows_ws(S, U, R, p, dt, max_substep, new_workspace())


@njit(nogil=True, cache=True, _nrt=False)
def _step_read_rows_ws(S, U, R, p, dt, max_substep, ws):
    for i in range(S.shape[0]):
        wk.walker_step_ws(S[i], U[i], p, dt, max_substep, ws)
        walker_readout_ws(S[i], U[i], p, R[i], ws)


@njit(nogil=True, cache=True)
def _read_rows(S, U, R, p):
    _read_rows_ws(S, U, R, p, new_workspace())


@njit(nogil=True, cache=True, _nrt=False)
def _read_rows_ws(S, U, R, p, ws):
    for i in range(S.shape[0]):
        walker_readout_ws(S[i], U[i], p, R[i], ws)

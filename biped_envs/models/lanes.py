"""Walkers in plain single support advanced side by side: the batch's fast path through ``walker_step``.

In a batch most walkers spend most control steps in single support with no event: one RK8 substep and nothing
else. This kernel takes the rows of a block (at most ``LANES``) that are in single support, copies the five
entries of the state that phase moves into columns of the block workspace (``new_block``: one column per walker),
and runs the RK8 step and the guards at both ends of it with the loop over walkers innermost: straight-line code
that LLVM compiles to vector instructions, four walkers per instruction here (AVX2). That needs the sines and
cosines of ``models.trig`` instead of calls into the C library, and ``error_model='numpy'``: Python's check for a
division by zero is a branch that stops the vectorizer (the mass matrix's determinant is positive in any case).

A walker takes the block's result only where ``walker_step`` would have taken the same path: no contact guard
already violated at the start, no guard crossing zero during the step, a finite end state, one substep
(``dt <= max_substep``). Every other walker of the block is left untouched for the caller to step alone. The
operations are those of ``integrator._rk8_active`` and ``systems.guards_and_rhs``, term by term in the same order,
so each walker's numbers are bit for bit those of ``walker_step`` (``tests/test_lanes.py``): the single env and the
batch still compute one trajectory, and a change to the single-support dynamics in ``compass_gait`` reaches both,
since both call its ``accelerations``, ``reaction`` and ``positive_power``, and the integrator's coefficient table.
The guards at the end of the step leave the sine and cosine of the stance angle and the stance foot's normal force,
which the batch's readout takes instead of computing them again (``lane_end_state``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DTH_ST,
    DTH_SW,
    N_INPUT,
    TH_ST,
    TH_SW,
    TOE_X,
    U_HIP,
    U_PUSH_X,
    U_PUSH_Y,
    U_STANCE_ANKLE,
    WORK,
    accelerations,
    positive_power,
    reaction,
)
from biped_envs.models.integrator import _A, _B, n_substeps
from biped_envs.models.params import FOOT_HEEL, FOOT_TOE, FRICTION
from biped_envs.models.systems import (
    BACK_LANDING,
    HEEL_STRIKE,
    HIP_GROUND,
    LIFT_OFF,
    N_SINGLE_GUARDS,
    SINGLE_SUPPORT_ACTIVE,
    SLIP,
    ZMP_HEEL,
    ZMP_TOE,
)
from biped_envs.models.trig import sincos

LANES = 64  # walkers per block: long loops for the vector units, a workspace (72 KiB) that stays in L2

# Slabs of the block workspace (``new_block``), each ``_SLAB_ROWS × LANES``: the stage derivatives first.
_STATE = 12  # the five active entries at the start of the step
_STAGE = 13  # ... at the current stage; at the end, the state after the step
_INPUT = 14  # the inputs (``N_INPUT`` rows)
_GUARDS_START = 15  # the single-support guards at the start
_GUARDS_END = 16  # ... at the end
_BOOK = 17  # the lanes' bookkeeping (rows below)
_N_SLABS = 18
_SIN_ST = N_SINGLE_GUARDS  # the guard slabs' next row: sin θ_st, for the readout (``lane_end_state``)
_SLAB_ROWS = max(N_SINGLE_GUARDS + 1, N_INPUT, len(SINGLE_SUPPORT_ACTIVE))
_LANE_ROW = 0  # which row of the batch a lane holds
_ROW_LANE = 1  # at a row's offset in the block: the lane that stepped it (−1.0 if none did)

# Lane row k holds state entry SINGLE_SUPPORT_ACTIVE[k]: θ_st, θ_sw, θ̇_st, θ̇_sw, work.
_TH1, _TH2, _DTH1, _DTH2, _WORK = range(5)
assert SINGLE_SUPPORT_ACTIVE == (TH_ST, TH_SW, DTH_ST, DTH_SW, WORK)


@njit(cache=True)
def new_block():
    """Scratch for ``step_block`` (contents are never carried from one call to the next)."""
    return np.empty((_N_SLABS, _SLAB_ROWS, LANES))


@njit(cache=True, inline='always')
def _dynamics(th1, th2, dth1, dth2, u_hip, u_ankle, push_x, push_y, p):
    """What ``systems.guards_and_rhs`` computes first in single support: sines, cosines, accelerations."""
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    dd1, dd2 = accelerations(s1, c1, s2, c2, dth1, dth2, u_hip, u_ankle, push_x, push_y, p)
    return s1, c1, s2, c2, dd1, dd2


@njit(cache=True, inline='always')
def _store_rates(K, l, dth1, dth2, dd1, dd2, u_hip, u_ankle):
    """Lane ``l`` of the vector field ``K`` (``compass_gait.single_support_rates``)."""
    K[_TH1, l] = dth1
    K[_TH2, l] = dth2
    K[_DTH1, l] = dd1
    K[_DTH2, l] = dd2
    K[_WORK, l] = positive_power(dth1, dth2, u_hip, u_ankle)


@njit(cache=True, inline='always', error_model='numpy')
def _rhs_lanes(W, Y, k, n, p):
    """The single-support vector field of the lanes' states ``Y`` into stage ``k`` of the derivatives."""
    U = W[_INPUT]
    K = W[k]
    for l in range(n):
        u_hip, u_ankle = U[U_HIP, l], U[U_STANCE_ANKLE, l]
        dth1, dth2 = Y[_DTH1, l], Y[_DTH2, l]
        _, _, _, _, dd1, dd2 = _dynamics(Y[_TH1, l], Y[_TH2, l], dth1, dth2, u_hip, u_ankle, U[U_PUSH_X, l],
                                         U[U_PUSH_Y, l], p)
        _store_rates(K, l, dth1, dth2, dd1, dd2, u_hip, u_ankle)


@njit(cache=True, inline='always', error_model='numpy')
def _guards_lanes(W, Y, G, n, p):
    """The single-support guards of the lanes' states ``Y`` into ``G`` (``systems.guards_and_rhs``); the vector
    field into stage 0 of the derivatives."""
    U = W[_INPUT]
    K = W[0]
    mu, toe, heel = p[FRICTION], p[FOOT_TOE], p[FOOT_HEEL]
    for l in range(n):
        u_hip, u_ankle = U[U_HIP, l], U[U_STANCE_ANKLE, l]
        push_x, push_y = U[U_PUSH_X, l], U[U_PUSH_Y, l]
        th1, th2, dth1, dth2 = Y[_TH1, l], Y[_TH2, l], Y[_DTH1, l], Y[_DTH2, l]
        s1, c1, s2, c2, dd1, dd2 = _dynamics(th1, th2, dth1, dth2, u_hip, u_ankle, push_x, push_y, p)
        _store_rates(K, l, dth1, dth2, dd1, dd2, u_hip, u_ankle)
        G[HEEL_STRIKE, l] = -(th1 + th2)
        G[BACK_LANDING, l] = th1 + th2
        G[HIP_GROUND, l] = c1
        fx, fy = reaction(s1, c1, s2, c2, dth1, dth2, dd1, dd2, push_x, push_y, p)
        G[LIFT_OFF, l] = fy
        G[SLIP, l] = mu * fy - abs(fx)
        G[ZMP_TOE, l] = toe * fy + u_ankle
        G[ZMP_HEEL, l] = heel * fy - u_ankle
        G[_SIN_ST, l] = s1


@njit(cache=True, error_model='numpy', _nrt=False)
def _rk8_lanes(W, n, h, p):
    """``integrator._rk8_active`` of single support on the lanes, from the derivatives at the start in stage 0:
    the state after the step into ``W[_STAGE]``. The stage sums are ``_rk8_active``'s, term by term (a loop over
    the coefficient table, adding one term at a time, gives the same numbers but LLVM vectorizes it less well)."""
    K = W
    X = W[_STATE]
    Y = W[_STAGE]
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[1, 0] * K[0, i, l])
    _rhs_lanes(W, Y, 1, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[2, 0] * K[0, i, l] + _A[2, 1] * K[1, i, l])
    _rhs_lanes(W, Y, 2, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[3, 0] * K[0, i, l] + _A[3, 2] * K[2, i, l])
    _rhs_lanes(W, Y, 3, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[4, 0] * K[0, i, l] + _A[4, 2] * K[2, i, l] + _A[4, 3] * K[3, i, l])
    _rhs_lanes(W, Y, 4, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[5, 0] * K[0, i, l] + _A[5, 3] * K[3, i, l] + _A[5, 4] * K[4, i, l])
    _rhs_lanes(W, Y, 5, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[6, 0] * K[0, i, l] + _A[6, 3] * K[3, i, l] + _A[6, 4] * K[4, i, l] +
                                     _A[6, 5] * K[5, i, l])
    _rhs_lanes(W, Y, 6, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[7, 0] * K[0, i, l] + _A[7, 3] * K[3, i, l] + _A[7, 4] * K[4, i, l] +
                                     _A[7, 5] * K[5, i, l] + _A[7, 6] * K[6, i, l])
    _rhs_lanes(W, Y, 7, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[8, 0] * K[0, i, l] + _A[8, 3] * K[3, i, l] + _A[8, 4] * K[4, i, l] +
                                     _A[8, 5] * K[5, i, l] + _A[8, 6] * K[6, i, l] + _A[8, 7] * K[7, i, l])
    _rhs_lanes(W, Y, 8, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[9, 0] * K[0, i, l] + _A[9, 3] * K[3, i, l] + _A[9, 4] * K[4, i, l] +
                                     _A[9, 5] * K[5, i, l] + _A[9, 6] * K[6, i, l] + _A[9, 7] * K[7, i, l] +
                                     _A[9, 8] * K[8, i, l])
    _rhs_lanes(W, Y, 9, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[10, 0] * K[0, i, l] + _A[10, 3] * K[3, i, l] + _A[10, 4] * K[4, i, l] +
                                     _A[10, 5] * K[5, i, l] + _A[10, 6] * K[6, i, l] + _A[10, 7] * K[7, i, l] +
                                     _A[10, 8] * K[8, i, l] + _A[10, 9] * K[9, i, l])
    _rhs_lanes(W, Y, 10, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_A[11, 0] * K[0, i, l] + _A[11, 3] * K[3, i, l] + _A[11, 4] * K[4, i, l] +
                                     _A[11, 5] * K[5, i, l] + _A[11, 6] * K[6, i, l] + _A[11, 7] * K[7, i, l] +
                                     _A[11, 8] * K[8, i, l] + _A[11, 9] * K[9, i, l] + _A[11, 10] * K[10, i, l])
    _rhs_lanes(W, Y, 11, n, p)
    for i in range(5):
        for l in range(n):
            Y[i, l] = X[i, l] + h * (_B[0] * K[0, i, l] + _B[5] * K[5, i, l] + _B[6] * K[6, i, l] +
                                     _B[7] * K[7, i, l] + _B[8] * K[8, i, l] + _B[9] * K[9, i, l] +
                                     _B[10] * K[10, i, l] + _B[11] * K[11, i, l])


@njit(cache=True, _nrt=False)
def _eligible(s, dt, max_substep):
    """Whether ``walker_step`` would make this step as one plain single-support substep (if no event occurs)."""
    if s[wk.MODE] != wk.SINGLE or not dt > 0.0:
        return False
    if n_substeps(dt, max_substep) != 1:
        return False
    # The entries the phase does not move are carried over, and walker_step's divergence test covers them too.
    return math.isfinite(s[BETA]) and math.isfinite(s[DBETA]) and math.isfinite(s[TOE_X])


@njit(cache=True, error_model='numpy', _nrt=False)
def step_block(S, U, lo, hi, p, dt, max_substep, W):
    """Advance the rows ``lo``..``hi`` (at most ``LANES``) of the batch ``S`` under the inputs ``U`` where the
    step is a plain single-support substep; ``lane_of_row`` says which rows are done (the others are unchanged and
    still to be stepped by ``walker_step``)."""
    book = W[_BOOK]
    X = W[_STATE]
    n = 0
    for j in range(lo, hi):
        book[_ROW_LANE, j - lo] = -1.0
        if _eligible(S[j], dt, max_substep):
            for k in range(5):
                X[k, n] = S[j, SINGLE_SUPPORT_ACTIVE[k]]
            for k in range(N_INPUT):
                W[_INPUT, k, n] = U[j, k]
            book[_LANE_ROW, n] = j
            n += 1
    if n == 0:
        return
    G0, G1 = W[_GUARDS_START], W[_GUARDS_END]
    _guards_lanes(W, X, G0, n, p)
    _rk8_lanes(W, n, dt, p)
    Y = W[_STAGE]
    _guards_lanes(W, Y, G1, n, p)
    for l in range(n):
        event = False
        for k in range(5):
            if not math.isfinite(Y[k, l]):
                event = True
        for g in range(N_SINGLE_GUARDS):
            if G0[g, l] >= 0.0 and G1[g, l] < 0.0:  # a crossing: walker_step locates it
                event = True
            if g >= LIFT_OFF and G0[g, l] < 0.0:  # a contact guard violated under the new inputs
                event = True
        if event:
            continue
        j = int(book[_LANE_ROW, l])
        s = S[j]
        for k in range(5):
            s[SINGLE_SUPPORT_ACTIVE[k]] = Y[k, l]
        s[wk.HEEL_STRUCK] = 0.0
        s[wk.SLIPPED] = 0.0
        book[_ROW_LANE, j - lo] = l


@njit(cache=True, inline='always')
def lane_of_row(W, offset):
    """The lane that stepped the block's row at ``offset`` in the last ``step_block``, −1 if none did."""
    return int(W[_BOOK, _ROW_LANE, offset])


@njit(cache=True, inline='always')
def lane_end_state(W, lane):
    """(sin θ_st, cos θ_st, stance foot's normal force) of a lane's walker after the step: what its readout needs,
    computed by the guards at the end of the step (the same operations as ``walker.contact_summary``'s)."""
    G = W[_GUARDS_END]
    return G[_SIN_ST, lane], G[HIP_GROUND, lane], G[LIFT_OFF, lane]


@njit(cache=True, _nrt=False)
def step_rows(S, U, lo, hi, p, dt, max_substep, ws, W):
    """``walker.walker_step_ws`` on the rows ``lo``..``hi`` (at most ``LANES``): the plain single-support steps
    side by side (``step_block``), the others one by one."""
    step_block(S, U, lo, hi, p, dt, max_substep, W)
    for j in range(lo, hi):
        if lane_of_row(W, j - lo) < 0:
            wk.walker_step_ws(S[j], U[j], p, dt, max_substep, ws)

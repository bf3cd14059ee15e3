"""Fixed-substep explicit Runge–Kutta integration with exact event location.

The method is Dormand and Prince's 8th-order, 12-stage scheme (the propagating formula of DOP853; Hairer, Nørsett
and Wanner, *Solving ODEs I*, 2nd ed., sec. II.10; coefficients as in SciPy's ``dop853_coefficients``). Used with a
fixed substep it costs 12 evaluations per 0.01 s and keeps the compass gait's energy to ~1e-13, where RK4 would need
about ten times the evaluations for the same error.

Events: after each substep every guard of the system is checked for a crossing from ``>= 0`` to ``< 0``. The
crossing time is then found by the Illinois variant of regula falsi on ``guard(RK8(x0, τ))`` — the guard of the
actual one-step solution of length τ, not of an interpolant — so the state at the event is as accurate as any
other integrated state and the result does not depend on where the control steps fall.

Cost: the kernels allocate nothing per step, and the hot ones are compiled without numba's reference counting
(``_nrt=False``): every array they see belongs to their caller for the whole call, and counting the references to
it cost an atomic increment and decrement per array argument per call, about a third of a walker step. They
return no arrays (an array returned across that boundary would have its count go wrong). Their scratch is one workspace array (``new_workspace``) that the
caller makes once (the batch once per chunk of walkers) and passes down. Only the entries of the state that the
system moves are integrated (``systems.*_ACTIVE``; the others are carried over unchanged, as the zero vector field
would), the guards share the accelerations and the sines and cosines with the vector field at the same state, the
first stage of a substep is the vector field computed with the guards at the end of the previous one, and the
root finder keeps the state at its last iterate instead of integrating to the event time again. None of this changes
a number: each value is computed by the same operations as before, only once.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from biped_envs.models import systems as sy
from biped_envs.models.compass_gait import N_STATE
from biped_envs.models.systems import MAX_GUARDS, guard_active_in, guard_value, guards_and_rhs, n_guards

NO_EVENT = -1
DIVERGED = -2

_B = np.array([0.054293734116568765, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585, 0.3111643669578199, -0.1521609496625161, 0.20136540080403034, 0.04471061572777259])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.05260015195876773, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0197250569845379, 0.0591751709536137, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.02958758547680685, 0.0, 0.08876275643042054, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.2413651341592667, 0.0, -0.8845494793282861, 0.924834003261792, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.037037037037037035, 0.0, 0.0, 0.17082860872947386, 0.12546768756682242, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.037109375, 0.0, 0.0, 0.17025221101954405, 0.06021653898045596, -0.017578125, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.03709200011850479, 0.0, 0.0, 0.17038392571223998, 0.10726203044637328, -0.015319437748624402, 0.008273789163814023, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.6241109587160757, 0.0, 0.0, -3.3608926294469414, -0.868219346841726, 27.59209969944671, 20.154067550477894, -43.48988418106996, 0.0, 0.0, 0.0, 0.0],
    [0.47766253643826434, 0.0, 0.0, -2.4881146199716677, -0.590290826836843, 21.230051448181193, 15.279233632882423, -33.28821096898486, -0.020331201708508627, 0.0, 0.0, 0.0],
    [-0.9371424300859873, 0.0, 0.0, 5.186372428844064, 1.0914373489967295, -8.149787010746927, -18.52006565999696, 22.739487099350505, 2.4936055526796523, -3.0467644718982196, 0.0, 0.0],
    [2.273310147516538, 0.0, 0.0, -10.53449546673725, -2.0008720582248625, -17.9589318631188, 27.94888452941996, -2.8589982771350235, -8.87285693353063, 12.360567175794303, 0.6433927460157636, 0.0],
])
_N_STAGES = 12
_ROOT_TOL = 1e-14
_ROOT_MAX_ITER = 60

# Rows of the workspace (``new_workspace``), each ``WS_COLS`` wide.
_K = 0  # rows 0..11: the stage derivatives (only the active entries are meaningful)
_STAGE = 12  # the state at the current stage
_X0 = 13  # the state at the start of the substep
_X1 = 14  # ... at its end
_XT = 15  # ... at the root finder's current time
_XB = 16  # ... at the earliest event found so far
_KN = 17  # the vector field at _X1, the first stage of the next substep
WS_G0 = 18  # guards at _X0
_G1 = 19  # guards at _X1
_GT = 20  # scratch for the guards at _XT
WS_VEC = 21  # scratch right-hand side of the four-bar's KKT solve
WS_MAT = 22  # rows 22..26: scratch KKT matrix (5 × 5)
WS_ROWS = 27
WS_COLS = max(N_STATE, MAX_GUARDS)


@njit(cache=True, inline='always')
def _copy(src, dst, n):
    for i in range(n):
        dst[i] = src[i]


@njit(cache=True)
def new_workspace():
    """Scratch for ``rk8_step_ws``, ``integrate_ws`` and the walker kernels (``WS_ROWS × WS_COLS``); contents
    are never carried from one call to the next."""
    return np.empty((WS_ROWS, WS_COLS))


@njit(cache=True, inline='always')
def _rhs(system, x, u, p, dx, ws):
    sy.rhs_in(system, x, u, p, dx, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])


@njit(cache=True, inline='always')
def _guards_and_rhs(system, x, u, p, g, dx, ws):
    guards_and_rhs(system, x, u, p, g, dx, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])


@njit(cache=True, inline='always')
def _rk8_active(system, active, x, u, p, h, out, ws):
    """The RK8 step of the entries ``active`` (a tuple, so that each loop has a fixed length); the other entries of
    ``out`` are those of ``x``. ``ws[_K]`` must hold the vector field at ``x``; the stages go to the rows after it.
    The stage sums are written out without the formula's zero coefficients, term by term in the order of the full
    sums, so that they are the same numbers."""
    stage = ws[_STAGE]
    for i in range(x.shape[0]):
        stage[i] = x[i]
    for i in active:
        stage[i] = x[i] + h * (_A[1, 0] * ws[0, i])
    _rhs(system, stage, u, p, ws[1], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[2, 0] * ws[0, i] + _A[2, 1] * ws[1, i])
    _rhs(system, stage, u, p, ws[2], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[3, 0] * ws[0, i] + _A[3, 2] * ws[2, i])
    _rhs(system, stage, u, p, ws[3], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[4, 0] * ws[0, i] + _A[4, 2] * ws[2, i] + _A[4, 3] * ws[3, i])
    _rhs(system, stage, u, p, ws[4], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[5, 0] * ws[0, i] + _A[5, 3] * ws[3, i] + _A[5, 4] * ws[4, i])
    _rhs(system, stage, u, p, ws[5], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[6, 0] * ws[0, i] + _A[6, 3] * ws[3, i] + _A[6, 4] * ws[4, i]
                            + _A[6, 5] * ws[5, i])
    _rhs(system, stage, u, p, ws[6], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[7, 0] * ws[0, i] + _A[7, 3] * ws[3, i] + _A[7, 4] * ws[4, i] + _A[7, 5] * ws[5, i]
                            + _A[7, 6] * ws[6, i])
    _rhs(system, stage, u, p, ws[7], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[8, 0] * ws[0, i] + _A[8, 3] * ws[3, i] + _A[8, 4] * ws[4, i] + _A[8, 5] * ws[5, i]
                            + _A[8, 6] * ws[6, i] + _A[8, 7] * ws[7, i])
    _rhs(system, stage, u, p, ws[8], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[9, 0] * ws[0, i] + _A[9, 3] * ws[3, i] + _A[9, 4] * ws[4, i] + _A[9, 5] * ws[5, i]
                            + _A[9, 6] * ws[6, i] + _A[9, 7] * ws[7, i] + _A[9, 8] * ws[8, i])
    _rhs(system, stage, u, p, ws[9], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[10, 0] * ws[0, i] + _A[10, 3] * ws[3, i] + _A[10, 4] * ws[4, i]
                            + _A[10, 5] * ws[5, i] + _A[10, 6] * ws[6, i] + _A[10, 7] * ws[7, i]
                            + _A[10, 8] * ws[8, i] + _A[10, 9] * ws[9, i])
    _rhs(system, stage, u, p, ws[10], ws)
    for i in active:
        stage[i] = x[i] + h * (_A[11, 0] * ws[0, i] + _A[11, 3] * ws[3, i] + _A[11, 4] * ws[4, i]
                            + _A[11, 5] * ws[5, i] + _A[11, 6] * ws[6, i] + _A[11, 7] * ws[7, i]
                            + _A[11, 8] * ws[8, i] + _A[11, 9] * ws[9, i] + _A[11, 10] * ws[10, i])
    _rhs(system, stage, u, p, ws[11], ws)
    for i in range(x.shape[0]):
        out[i] = x[i]
    for i in active:
        out[i] = x[i] + h * (_B[0] * ws[0, i] + _B[5] * ws[5, i] + _B[6] * ws[6, i] + _B[7] * ws[7, i]
                          + _B[8] * ws[8, i] + _B[9] * ws[9, i] + _B[10] * ws[10, i] + _B[11] * ws[11, i])


@njit(cache=True, _nrt=False)
def _rk8(system, x, u, p, h, out, ws):
    if system == sy.SINGLE_SUPPORT:
        _rk8_active(system, sy.SINGLE_SUPPORT_ACTIVE, x, u, p, h, out, ws)
    elif system == sy.PUSH_OFF:
        _rk8_active(system, sy.PUSH_OFF_ACTIVE, x, u, p, h, out, ws)
    elif system == sy.MOVING_FOOT:
        _rk8_active(system, sy.MOVING_FOOT_ACTIVE, x, u, p, h, out, ws)
    elif system == sy.SIMPLEST_WALKER:
        _rk8_active(system, sy.SIMPLEST_WALKER_ACTIVE, x, u, p, h, out, ws)
    else:
        _rk8_active(system, sy.RIMLESS_WHEEL_ACTIVE, x, u, p, h, out, ws)


@njit(cache=True)
def rk8_step(system, x, u, p, h, out):
    """One step of length ``h`` of the 8th-order Dormand–Prince formula, written to ``out`` (``N_STATE``)."""
    rk8_step_ws(system, x, u, p, h, out, new_workspace())


@njit(cache=True, _nrt=False)
def rk8_step_ws(system, x, u, p, h, out, ws):
    """``rk8_step`` with the scratch ``ws`` (``new_workspace``)."""
    _rhs(system, x, u, p, ws[_K], ws)
    _rk8(system, x, u, p, h, out, ws)


@njit(cache=True, _nrt=False)
def _locate_crossing(system, index, x0, u, p, h, g_start, g_end, ws):
    """Time τ in [0, h] at which guard ``index`` crosses zero (Illinois regula falsi on the RK8 solution).

    ``ws[_K]`` holds the vector field at ``x0``; on return ``ws[_XT]`` holds the RK8 solution at τ."""
    xt = ws[_XT]
    g = ws[_GT]
    lo, hi = 0.0, h
    g_lo, g_hi = g_start, g_end
    if g_lo == 0.0:
        _rk8(system, x0, u, p, 0.0, xt, ws)
        return 0.0
    side = 0
    tau = hi
    for _ in range(_ROOT_MAX_ITER):
        tau = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        _rk8(system, x0, u, p, tau, xt, ws)
        g_tau = guard_value(system, index, xt, u, p, g, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
        if g_tau == 0.0 or hi - lo < _ROOT_TOL:
            break
        if (g_tau > 0.0) == (g_lo > 0.0):
            lo, g_lo = tau, g_tau
            if side == -1:
                g_hi *= 0.5
            side = -1
        else:
            hi, g_hi = tau, g_tau
            if side == 1:
                g_lo *= 0.5
            side = 1
        if abs(g_tau) < _ROOT_TOL:
            break
    return tau


@njit(cache=True, inline='always')
def n_substeps(duration, max_substep):
    """The number of equal substeps no longer than ``max_substep`` that ``duration`` is cut into."""
    return max(1, int(math.ceil(duration / max_substep - 1e-9)))


@njit(cache=True)
def integrate(system, x, u, p, duration, max_substep, out):
    """Integrate ``system`` from ``x`` for ``duration`` or until the first event.

    The interval is cut into equal substeps no longer than ``max_substep``. Returns ``(elapsed, event)``: the time
    integrated and the index of the guard that fired (``NO_EVENT`` if none, ``DIVERGED`` if the state stopped being
    finite, in which case ``out`` holds the last finite state). ``out`` receives the final state.
    """
    ws = new_workspace()
    prepare(system, x, u, p, ws)
    return integrate_prepared(system, x, u, p, duration, max_substep, out, ws)


@njit(cache=True, _nrt=False)
def prepare(system, x, u, p, ws):
    """Guards (into ``ws[WS_G0]``) and vector field at ``x``: what ``integrate_prepared`` starts from."""
    _guards_and_rhs(system, x, u, p, ws[WS_G0], ws[_K], ws)


@njit(cache=True, _nrt=False)
def integrate_prepared(system, x, u, p, duration, max_substep, out, ws):
    """``integrate`` after ``prepare(system, x, u, p, ws)``; ``out`` may be ``x`` itself."""
    n = x.shape[0]
    m = n_guards(system)
    x0, x1, xb = ws[_X0], ws[_X1], ws[_XB]
    g0, g1 = ws[WS_G0], ws[_G1]
    _copy(x, x0, n)
    if duration <= 0.0:
        _copy(x0, out, n)
        return 0.0, NO_EVENT
    n_sub = n_substeps(duration, max_substep)
    h = duration / n_sub
    t = 0.0
    for sub in range(n_sub):
        if sub > 0:
            for i in range(n):
                ws[_K, i] = ws[_KN, i]
        _rk8(system, x0, u, p, h, x1, ws)
        for i in range(n):
            if not math.isfinite(x1[i]):
                _copy(x0, out, n)
                return t, DIVERGED
        _guards_and_rhs(system, x1, u, p, g1, ws[_KN], ws)
        best_tau = h + 1.0
        best = NO_EVENT
        for j in range(m):
            if g0[j] >= 0.0 and g1[j] < 0.0:
                tau = _locate_crossing(system, j, x0, u, p, h, g0[j], g1[j], ws)
                if tau < best_tau:
                    if guard_active_in(system, j, ws[_XT], u, p, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5]):
                        best_tau = tau
                        best = j
                        _copy(ws[_XT], xb, n)
        if best != NO_EVENT:
            _copy(xb, out, n)
            return t + best_tau, best
        _copy(x1, x0, n)
        _copy(g1, g0, m)
        t += h
    _copy(x0, out, n)
    return duration, NO_EVENT

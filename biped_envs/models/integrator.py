"""Fixed-substep explicit Runge–Kutta integration with exact event location.

The method is Dormand and Prince's 8th-order, 12-stage scheme (the propagating formula of DOP853; Hairer, Nørsett
and Wanner, *Solving ODEs I*, 2nd ed., sec. II.10; coefficients as in SciPy's ``dop853_coefficients``). Used with a
fixed substep it costs 12 evaluations per 0.01 s and keeps the compass gait's energy to ~1e-13, where RK4 would need
about ten times the evaluations for the same error.

Events: after each substep every guard of the system is checked for a crossing from ``>= 0`` to ``< 0``. The
crossing time is then found by the Illinois variant of regula falsi on ``guard(RK8(x0, τ))`` — the guard of the
actual one-step solution of length τ, not of an interpolant — so the state at the event is as accurate as any
other integrated state and the result does not depend on where the control steps fall.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from biped_envs.models.systems import MAX_GUARDS, guard_active, guards, n_guards, rhs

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


@njit(cache=True)
def rk8_step(system, x, u, p, h, out):
    """One step of length ``h`` of the 8th-order Dormand–Prince formula, written to ``out``."""
    n = x.shape[0]
    k = np.empty((_N_STAGES, n))
    stage = np.empty(n)
    rhs(system, x, u, p, k[0])
    for s in range(1, _N_STAGES):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * k[j, i]
            stage[i] = x[i] + h * acc
        rhs(system, stage, u, p, k[s])
    for i in range(n):
        acc = 0.0
        for s in range(_N_STAGES):
            acc += _B[s] * k[s, i]
        out[i] = x[i] + h * acc


@njit(cache=True)
def _guard_at(system, index, x0, u, p, tau, xt, g):
    rk8_step(system, x0, u, p, tau, xt)
    guards(system, xt, u, p, g)
    return g[index]


@njit(cache=True)
def _locate_crossing(system, index, x0, u, p, h, g_start, g_end):
    """Time τ in [0, h] at which guard ``index`` crosses zero (Illinois regula falsi on the RK8 solution)."""
    xt = np.empty(x0.shape[0])
    g = np.empty(MAX_GUARDS)
    lo, hi = 0.0, h
    g_lo, g_hi = g_start, g_end
    if g_lo == 0.0:
        return 0.0
    side = 0
    tau = hi
    for _ in range(_ROOT_MAX_ITER):
        tau = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        g_tau = _guard_at(system, index, x0, u, p, tau, xt, g)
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


@njit(cache=True)
def integrate(system, x, u, p, duration, max_substep, out):
    """Integrate ``system`` from ``x`` for ``duration`` or until the first event.

    The interval is cut into equal substeps no longer than ``max_substep``. Returns ``(elapsed, event)``: the time
    integrated and the index of the guard that fired (``NO_EVENT`` if none, ``DIVERGED`` if the state stopped being
    finite, in which case ``out`` holds the last finite state). ``out`` receives the final state.
    """
    n = x.shape[0]
    m = n_guards(system)
    out[:] = x
    if duration <= 0.0:
        return 0.0, NO_EVENT
    n_sub = max(1, int(math.ceil(duration / max_substep - 1e-9)))
    h = duration / n_sub
    g0 = np.empty(MAX_GUARDS)
    g1 = np.empty(MAX_GUARDS)
    x0 = out.copy()
    x1 = np.empty(n)
    guards(system, x0, u, p, g0)
    t = 0.0
    for _ in range(n_sub):
        rk8_step(system, x0, u, p, h, x1)
        for i in range(n):
            if not math.isfinite(x1[i]):
                out[:] = x0
                return t, DIVERGED
        guards(system, x1, u, p, g1)
        best_tau = h + 1.0
        best = NO_EVENT
        for j in range(m):
            if g0[j] >= 0.0 and g1[j] < 0.0:
                tau = _locate_crossing(system, j, x0, u, p, h, g0[j], g1[j])
                if tau < best_tau:
                    rk8_step(system, x0, u, p, tau, out)
                    if guard_active(system, j, out, u, p):
                        best_tau = tau
                        best = j
        if best != NO_EVENT:
            rk8_step(system, x0, u, p, best_tau, out)
            return t + best_tau, best
        x0[:] = x1
        g0[:] = g1
        t += h
    out[:] = x0
    return duration, NO_EVENT

"""Compass gait with massless flat feet: continuous dynamics, contact forces and impact maps (thesis ch. 3.4–6).

Conventions (docs/conventions.md): slope frame with x along the ground in the walking direction and y along its
normal; gravity ``g (sin γ, −cos γ)``. Leg angles θ from the ground normal to the foot→hip line, positive when the
hip is ahead of the foot. Torques act on legs, positive in the sense in which θ grows.

The walker is three point masses: ``hip_mass`` at the hip, ``leg_mass`` on each leg at a = ``leg_com`` from its
foot (b = L − a from the hip). With the stance ankle at the origin, in the state ``(θ1, θ2) = (θ_st, θ_sw)``:

    hip          H  = L (sin θ1, cos θ1)
    stance mass  P1 = a (sin θ1, cos θ1)
    swing mass   P2 = H − b (sin θ2, cos θ2)

Lagrange's equations (thesis eq. 3.15, re-derived: the thesis prints the Coriolis matrix with a sign error and
drops the slope) give ``M(q) q̈ + c(q, q̇) + G(q) = Q`` with

    M = [[mH L² + m a² + m L², −m L b cos(θ1 − θ2)], [−m L b cos(θ1 − θ2), m b²]]
    c = [−m L b sin(θ1 − θ2) θ̇2², m L b sin(θ1 − θ2) θ̇1²]
    G = [−(mH L + m a + m L) g sin(θ1 + γ), m b g sin(θ2 + γ)]
    Q = [τ_ankle − τ_hip, τ_hip] + J_Hᵀ F_push

Double support with the rear heel raised is the four-bar of thesis ch. 6: coordinates ``(θ_front, θ_rear, β)``
with the rear foot (massless, pitch β about its toe) closing the loop; it is integrated with Lagrange multipliers
and Baumgarte stabilisation (eq. 6.9–6.14) and the multiplier is the toe's ground reaction.

All functions are numba kernels on float arrays so that the single env and the batched env share them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from biped_envs.models.linalg import solve_in_place
from biped_envs.models.params import (
    BAUMGARTE,
    COS_SLOPE,
    DYNAMIC_FRICTION,
    FOOT_HEEL,
    FOOT_TOE,
    GRAVITY,
    HIP_MASS,
    LEG_COM,
    LEG_LENGTH,
    LEG_MASS,
    SIN_SLOPE,
    SLOPE,
)
from biped_envs.models.trig import sincos

# Layout of the integrated state vector.
TH_ST = 0  # stance (front) leg angle
TH_SW = 1  # swing (rear) leg angle
BETA = 2  # rear foot pitch about its toe (four-bar only)
DTH_ST = 3
DTH_SW = 4
DBETA = 5
WORK = 6  # cumulative positive actuator work
TOE_X = 7  # rear toe position relative to the front ankle (four-bar only; constant)
# The stance foot of the moving-foot phase (``moving_foot_solve``): its contact point's displacement along the ground
# since the phase began, the slip velocity, and the work friction has dissipated (all phases, cumulative); then
# the phase's two constants: the slip direction σ (+1, −1; 0 sticking) and the pivot (``PIVOT_*``).
FOOT_X = 8
DFOOT_X = 9
FRICTION_LOSS = 10
SLIDE_DIR = 11
PIVOT = 12
N_STATE = 13

# The stance foot's pivot: flat on the ground, or rolling on its toe (heel raised, pitch β > 0) or its heel (β < 0).
PIVOT_FLAT = 0.0
PIVOT_TOE = 1.0
PIVOT_HEEL = -1.0

# Layout of the input vector (held constant over a control step).
U_HIP = 0
U_STANCE_ANKLE = 1
U_TRAILING_ANKLE = 2
U_PUSH_X = 3
U_PUSH_Y = 4
N_INPUT = 5


@njit(cache=True, inline='always')
def _gravity_vector(p):
    g = p[GRAVITY]
    return g * p[SIN_SLOPE], -g * p[COS_SLOPE]


@njit(cache=True, inline='always')
def _leg_dynamics_sc(s1, c1, s2, c2, dth1, dth2, p):
    """``leg_dynamics`` from the sines and cosines of the leg angles: the hot path computes each only once
    (sin(θ1 − θ2), cos(θ1 − θ2) and sin(θ + γ) follow from them and the stored sin γ, cos γ)."""
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    g = p[GRAVITY]
    sg, cg = p[SIN_SLOPE], p[COS_SLOPE]
    c12 = c1 * c2 + s1 * s2
    s12 = s1 * c2 - c1 * s2
    m11 = mh * L * L + m * a * a + m * L * L
    m12 = -m * L * b * c12
    m22 = m * b * b
    bias1 = -m * L * b * s12 * dth2 * dth2 - (mh * L + m * a + m * L) * g * (s1 * cg + c1 * sg)
    bias2 = m * L * b * s12 * dth1 * dth1 + m * b * g * (s2 * cg + c2 * sg)
    return m11, m12, m22, bias1, bias2


@njit(cache=True, inline='always')
def leg_dynamics(th1, th2, dth1, dth2, p):
    """Mass matrix entries, and the bias vector c + G, of the two-leg system (module docstring)."""
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    return _leg_dynamics_sc(s1, c1, s2, c2, dth1, dth2, p)


@njit(cache=True, inline='always')
def accelerations(s1, c1, s2, c2, dth1, dth2, u_hip, u_ankle, push_x, push_y, p):
    """The single-support leg accelerations from scalars only: the sines and cosines of the leg angles, the rates
    and the inputs. The block kernels (``models.lanes``) call it in their loops over walkers, the array versions
    below on one walker: the same operations either way."""
    m11, m12, m22, bias1, bias2 = _leg_dynamics_sc(s1, c1, s2, c2, dth1, dth2, p)
    L = p[LEG_LENGTH]
    push1 = L * (c1 * push_x - s1 * push_y)
    q1 = u_ankle - u_hip + push1 - bias1
    q2 = u_hip - bias2
    det = m11 * m22 - m12 * m12
    return (m22 * q1 - m12 * q2) / det, (m11 * q2 - m12 * q1) / det


@njit(cache=True, inline='always')
def single_support_accel_sc(x, u, p, s1, c1, s2, c2):
    """``single_support_accel`` from the sines and cosines of the leg angles (the kernels share them with the
    ground reaction and the guards)."""
    return accelerations(s1, c1, s2, c2, x[DTH_ST], x[DTH_SW], u[U_HIP], u[U_STANCE_ANKLE], u[U_PUSH_X],
                         u[U_PUSH_Y], p)


@njit(cache=True, inline='always')
def single_support_accel(x, u, p):
    """Leg angular accelerations in single support under the inputs ``u``."""
    s1, c1 = sincos(x[TH_ST])
    s2, c2 = sincos(x[TH_SW])
    return single_support_accel_sc(x, u, p, s1, c1, s2, c2)


@njit(cache=True, inline='always')
def mass_accelerations_sc(s1, c1, s2, c2, dth1, dth2, ddth1, ddth2, p):
    """``mass_accelerations`` from the sines and cosines of the leg angles."""
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    # d²/dt² of r(θ) = l (sin θ, cos θ) is l (cos θ θ̈ − sin θ θ̇², −sin θ θ̈ − cos θ θ̇²).
    ax1 = c1 * ddth1 - s1 * dth1 * dth1
    ay1 = -s1 * ddth1 - c1 * dth1 * dth1
    ax2 = c2 * ddth2 - s2 * dth2 * dth2
    ay2 = -s2 * ddth2 - c2 * dth2 * dth2
    fx = (mh + m) * L * ax1 + m * a * ax1 - m * b * ax2
    fy = (mh + m) * L * ay1 + m * a * ay1 - m * b * ay2
    return fx, fy


@njit(cache=True, inline='always')
def mass_accelerations(th1, th2, dth1, dth2, ddth1, ddth2, p):
    """Σ m_i a_i of the three point masses (slope frame), the total rate of change of linear momentum."""
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    return mass_accelerations_sc(s1, c1, s2, c2, dth1, dth2, ddth1, ddth2, p)


@njit(cache=True, inline='always')
def reaction(s1, c1, s2, c2, dth1, dth2, dd1, dd2, push_x, push_y, p):
    """The single-support ground reaction from scalars only (as ``accelerations``)."""
    fx, fy = mass_accelerations_sc(s1, c1, s2, c2, dth1, dth2, dd1, dd2, p)
    gx, gy = _gravity_vector(p)
    mtot = p[HIP_MASS] + 2.0 * p[LEG_MASS]
    return fx - mtot * gx - push_x, fy - mtot * gy - push_y


@njit(cache=True, inline='always')
def single_support_reaction_sc(x, u, p, s1, c1, s2, c2, dd1, dd2):
    """``single_support_reaction`` from the sines and cosines of the leg angles and the accelerations."""
    return reaction(s1, c1, s2, c2, x[DTH_ST], x[DTH_SW], dd1, dd2, u[U_PUSH_X], u[U_PUSH_Y], p)


@njit(cache=True, inline='always')
def single_support_reaction(x, u, p):
    """Ground reaction on the stance foot ``(F_x, F_y)`` in single support (Newton: Σ m a = F + F_push + m g)."""
    th1, th2 = x[TH_ST], x[TH_SW]
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    dd1, dd2 = single_support_accel_sc(x, u, p, s1, c1, s2, c2)
    return single_support_reaction_sc(x, u, p, s1, c1, s2, c2, dd1, dd2)


@njit(cache=True, inline='always')
def single_support_rates(x, u, dd1, dd2, dx):
    """The single-support vector field ``dx`` from the accelerations (only the entries the phase moves: the
    integrator leaves the others alone)."""
    dx[TH_ST] = x[DTH_ST]
    dx[TH_SW] = x[DTH_SW]
    dx[DTH_ST] = dd1
    dx[DTH_SW] = dd2
    dx[WORK] = positive_power(x[DTH_ST], x[DTH_SW], u[U_HIP], u[U_STANCE_ANKLE])


@njit(cache=True, inline='always')
def positive_power(dth1, dth2, u_hip, u_ankle):
    """The rate of the positive actuator work in single support (ankle and hip, each counted only while it
    does work)."""
    return max(0.0, u_ankle * dth1) + max(0.0, u_hip * (dth2 - dth1))


@njit(cache=True)
def push_off_solve(x, u, p):
    """Four-bar double support (thesis eq. 6.9–6.14): accelerations of (θ_front, θ_rear, β) and the toe reaction.

    Coordinates q = (θ1, θ2, β): front leg, rear leg and rear-foot pitch about its toe. The loop closure
    Φ(q) = H(θ1) − L (sin θ2, cos θ2) − (toe + l_t (−cos β, sin β)) = 0 says that the rear ankle reached down the
    rear leg is the ankle reached from the toe along the foot. The KKT system
    [[M, Φ_qᵀ], [Φ_q, 0]] [q̈; λ] = [Q − c − G; Γ − 2k Φ̇ − k² Φ] is solved with Baumgarte rate k; the foot is
    massless, so M has a zero β row and the toe's ground reaction is −λ.
    """
    return push_off_solve_in(x, u, p, np.empty((5, 5)), np.empty(5))


@njit(cache=True)
def push_off_solve_in(x, u, p, kkt, rhs):
    """``push_off_solve`` with the KKT matrix (5 × 5) and right-hand side (5) in the caller's scratch arrays,
    which it overwrites: the hot path allocates nothing."""
    th1, th2, beta = x[TH_ST], x[TH_SW], x[BETA]
    dth1, dth2, dbeta = x[DTH_ST], x[DTH_SW], x[DBETA]
    L = p[LEG_LENGTH]
    lt = p[FOOT_TOE]
    k = p[BAUMGARTE]
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    m11, m12, m22, bias1, bias2 = _leg_dynamics_sc(s1, c1, s2, c2, dth1, dth2, p)
    sb, cb = math.sin(beta), math.cos(beta)
    kkt[:, :] = 0.0
    kkt[0, 0] = m11
    kkt[0, 1] = m12
    kkt[1, 0] = m12
    kkt[1, 1] = m22
    # Φ_q: columns ∂Φ/∂θ1, ∂Φ/∂θ2, ∂Φ/∂β.
    j00, j10 = L * c1, -L * s1
    j01, j11 = -L * c2, L * s2
    j02, j12 = -lt * sb, -lt * cb
    kkt[3, 0] = kkt[0, 3] = j00
    kkt[3, 1] = kkt[1, 3] = j01
    kkt[3, 2] = kkt[2, 3] = j02
    kkt[4, 0] = kkt[0, 4] = j10
    kkt[4, 1] = kkt[1, 4] = j11
    kkt[4, 2] = kkt[2, 4] = j12
    u_hip, u_front, u_rear = u[U_HIP], u[U_STANCE_ANKLE], u[U_TRAILING_ANKLE]
    push1 = L * (c1 * u[U_PUSH_X] - s1 * u[U_PUSH_Y])
    rhs[0] = u_front - u_hip + push1 - bias1
    rhs[1] = u_hip + u_rear - bias2
    rhs[2] = -u_rear
    phi_y = L * c1 - L * c2 - lt * sb
    dphi_y = j10 * dth1 + j11 * dth2 + j12 * dbeta
    gamma_y = L * c1 * dth1 * dth1 - L * c2 * dth2 * dth2 - lt * sb * dbeta * dbeta
    rhs[3] = _push_off_closure_x(x, p)
    rhs[4] = gamma_y - 2.0 * k * dphi_y - k * k * phi_y
    sigma = x[SLIDE_DIR]
    if sigma != 0.0:
        # The front ankle slides: ẍ_A = rhs[3] − Φx_θ q̈ (the x closure row) is eliminated from the legs' rows
        # (their m_A terms) and from the friction row F_x + μd σ F_y = 0, which replaces the x closure row.
        mh, m, a = p[HIP_MASS], p[LEG_MASS], p[LEG_COM]
        mb = m * (L - a)
        mtot = mh + 2.0 * m
        kc = (mh + m) * L + m * a
        gx, gy = _gravity_vector(p)
        f = p[DYNAMIC_FRICTION] * sigma
        cx0, cx1 = kc * c1, -mb * c2  # the x_A column of the legs' rows (and the θ̈ terms of the x momentum)
        cy0, cy1 = -kc * s1, mb * s2
        fxc = -kc * s1 * dth1 * dth1 + mb * s2 * dth2 * dth2 - mtot * gx - u[U_PUSH_X]
        fyc = -kc * c1 * dth1 * dth1 + mb * c2 * dth2 * dth2 - mtot * gy - u[U_PUSH_Y]
        r3 = rhs[3]
        for row, col_x in ((0, cx0), (1, cx1)):
            kkt[row, 0] -= col_x * j00
            kkt[row, 1] -= col_x * j01
            kkt[row, 2] -= col_x * j02
            rhs[row] -= col_x * r3
        kkt[3, 0] = cx0 + f * cy0 - mtot * j00
        kkt[3, 1] = cx1 + f * cy1 - mtot * j01
        kkt[3, 2] = -mtot * j02
        kkt[3, 3] = 1.0
        kkt[3, 4] = f
        rhs[3] = -(fxc + f * fyc) - mtot * r3
    sol = solve_in_place(kkt, rhs)
    return sol[0], sol[1], sol[2], -sol[3], -sol[4]


@njit(cache=True, inline='always')
def _push_off_closure_x(x, p):
    """The x row of the four-bar's closure at the acceleration level, Φx_q q̈ (+ ẍ_A) = Γx − 2k Φ̇x − k² Φx, with
    the front ankle at ``FOOT_X`` (sliding at ``DFOOT_X``; both zero while it sticks)."""
    th1, th2, beta = x[TH_ST], x[TH_SW], x[BETA]
    dth1, dth2, dbeta = x[DTH_ST], x[DTH_SW], x[DBETA]
    L = p[LEG_LENGTH]
    lt = p[FOOT_TOE]
    k = p[BAUMGARTE]
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    sb, cb = math.sin(beta), math.cos(beta)
    phi_x = L * s1 - L * s2 - (x[TOE_X] - lt * cb)
    dphi_x = L * c1 * dth1 - L * c2 * dth2 - lt * sb * dbeta
    if x[SLIDE_DIR] != 0.0:
        phi_x += x[FOOT_X]
        dphi_x += x[DFOOT_X]
    gamma_x = L * s1 * dth1 * dth1 - L * s2 * dth2 * dth2 + lt * cb * dbeta * dbeta
    return gamma_x - 2.0 * k * dphi_x - k * k * phi_x


@njit(cache=True, inline='always')
def push_off_slide_accel(x, p, dd1, dd2, ddb):
    """The sliding front ankle's acceleration ẍ_A in the four-bar, from the x closure row."""
    L, lt = p[LEG_LENGTH], p[FOOT_TOE]
    return (_push_off_closure_x(x, p) - L * sincos(x[TH_ST])[1] * dd1 + L * sincos(x[TH_SW])[1] * dd2
            + lt * math.sin(x[BETA]) * ddb)


@njit(cache=True, inline='always')
def push_off_slide_rates(x, ddxa, front_fy, p, dx):
    """The four-bar's entries of the sliding front foot: its displacement, slip velocity and friction loss
    μd F_y |ẋ_A| (all zero rates while it sticks)."""
    dx[FOOT_X] = x[DFOOT_X]
    dx[DFOOT_X] = ddxa
    dx[FRICTION_LOSS] = p[DYNAMIC_FRICTION] * x[SLIDE_DIR] * front_fy * x[DFOOT_X]


@njit(cache=True, inline='always')
def push_off_rates(x, u, dd1, dd2, ddb, dx):
    """The four-bar's vector field ``dx`` from its accelerations (the entries the phase moves)."""
    dx[TH_ST] = x[DTH_ST]
    dx[TH_SW] = x[DTH_SW]
    dx[BETA] = x[DBETA]
    dx[DTH_ST] = dd1
    dx[DTH_SW] = dd2
    dx[DBETA] = ddb
    dx[WORK] = (max(0.0, u[U_STANCE_ANKLE] * x[DTH_ST]) + max(0.0, u[U_HIP] * (x[DTH_SW] - x[DTH_ST]))
                + max(0.0, u[U_TRAILING_ANKLE] * (x[DTH_SW] - x[DBETA])))


@njit(cache=True, inline='always')
def push_off_reactions_from(x, u, p, dd1, dd2, toe_x, toe_y):
    """``push_off_reactions`` from the solution of ``push_off_solve``."""
    fx, fy = mass_accelerations(x[TH_ST], x[TH_SW], x[DTH_ST], x[DTH_SW], dd1, dd2, p)
    gx, gy = _gravity_vector(p)
    mtot = p[HIP_MASS] + 2.0 * p[LEG_MASS]
    ffy = fy - mtot * gy - u[U_PUSH_Y] - toe_y
    if x[SLIDE_DIR] != 0.0:  # the sliding front foot's reaction lies on its cone's edge (the friction row)
        return -p[DYNAMIC_FRICTION] * x[SLIDE_DIR] * ffy, ffy, toe_x, toe_y
    return fx - mtot * gx - u[U_PUSH_X] - toe_x, ffy, toe_x, toe_y


@njit(cache=True)
def push_off_reactions(x, u, p):
    """Ground reactions ``(F_front_x, F_front_y, F_toe_x, F_toe_y)`` in the four-bar double support."""
    dd1, dd2, _, toe_x, toe_y = push_off_solve(x, u, p)
    return push_off_reactions_from(x, u, p, dd1, dd2, toe_x, toe_y)


@njit(cache=True)
def rest_reactions(x, u, p):
    """Ground reactions ``(F_front_x, F_front_y, F_rear_x, F_rear_y)`` standing still on two flat feet.

    Statics of the two legs (moments about the hip, torques in the leg-angle sense) and of the whole walker:
        −L cos θ2 R_rx + L sin θ2 R_ry − m g b sin(θ2 + γ) + τ_rear + τ_hip = 0
        −L cos θ1 R_fx + L sin θ1 R_fy − m g b sin(θ1 + γ) + τ_front − τ_hip = 0
        R_fx + R_rx + F_push_x + m_tot g_x = 0,   R_fy + R_ry + F_push_y + m_tot g_y = 0
    The push acts at the hip, so it enters only the force balance. (Thesis ch. 5.1.4 solves the symmetric,
    torque-free case; its printed R_x lacks a factor tan α on the leg-mass term: R_x = tan α (m g a / L + M g / 2).)
    """
    s1, c1 = sincos(x[TH_ST])
    s2, c2 = sincos(x[TH_SW])
    return rest_reactions_sc(s1, c1, s2, c2, u[U_HIP], u[U_STANCE_ANKLE], u[U_TRAILING_ANKLE], u[U_PUSH_X],
                             u[U_PUSH_Y], p)


@njit(cache=True, inline='always')
def rest_reactions_sc(s1, c1, s2, c2, u_hip, u_front, u_rear, push_x, push_y, p):
    """``rest_reactions`` from the sines and cosines of the leg angles and the inputs, eliminated by hand: the
    force balances give the rear foot's reaction as the total less the front foot's, and the two moment balances
    are then a 2 × 2 system in the front reaction with determinant L² sin(θ1 − θ2), non-zero while the feet are
    apart. (A general 4 × 4 solve with pivoting gave the same numbers to rounding at several times the cost, and
    standing walkers are a quarter of a random-action batch.)"""
    m, L, a = p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    g = p[GRAVITY]
    sg, cg = p[SIN_SLOPE], p[COS_SLOPE]
    gx, gy = _gravity_vector(p)
    mtot = p[HIP_MASS] + 2.0 * m
    rear_moment = m * g * b * (s2 * cg + c2 * sg) - u_rear - u_hip  # −L cos θ2 R_rx + L sin θ2 R_ry
    front_moment = m * g * b * (s1 * cg + c1 * sg) - u_front + u_hip  # −L cos θ1 R_fx + L sin θ1 R_fy
    total_x = -push_x - mtot * gx  # R_fx + R_rx
    total_y = -push_y - mtot * gy  # R_fy + R_ry
    # The rear balance with R_r = total − R_f:  L cos θ2 R_fx − L sin θ2 R_fy = rear_moment + L (cos θ2 total_x
    # − sin θ2 total_y); with the front balance, Cramer's rule.
    rear = rear_moment + L * (c2 * total_x - s2 * total_y)
    det = L * (s1 * c2 - c1 * s2)
    ffx = (s1 * rear + s2 * front_moment) / det
    ffy = (c1 * rear + c2 * front_moment) / det
    return ffx, ffy, total_x - ffx, total_y - ffy


@njit(cache=True)
def _cross(rx, ry, vx, vy):
    return rx * vy - ry * vx


@njit(cache=True)
def _impact_momenta(th1, th2, dth1, dth2, p):
    """Angular momenta that the heel strike conserves, in coordinates (θ1, θ2, θ̇1, θ̇2) whose stance foot is fixed.

    Returns the whole walker's momentum about the stance foot and about the swing foot, and each leg mass's momentum
    about the hip. Before the impact the landing foot is the swing foot; after it the coordinates swap roles.
    """
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    hx, hy = L * s1, L * c1
    vhx, vhy = L * c1 * dth1, -L * s1 * dth1
    p1x, p1y = a * s1, a * c1
    v1x, v1y = a * c1 * dth1, -a * s1 * dth1
    p2x, p2y = hx - b * s2, hy - b * c2
    v2x, v2y = vhx - b * c2 * dth2, vhy + b * s2 * dth2
    fx, fy = hx - L * s2, hy - L * c2  # swing foot
    about_stance_foot = (mh * _cross(hx, hy, vhx, vhy) + m * _cross(p1x, p1y, v1x, v1y)
                         + m * _cross(p2x, p2y, v2x, v2y))
    about_swing_foot = (mh * _cross(hx - fx, hy - fy, vhx, vhy) + m * _cross(p1x - fx, p1y - fy, v1x, v1y)
                        + m * _cross(p2x - fx, p2y - fy, v2x, v2y))
    stance_leg_about_hip = m * _cross(p1x - hx, p1y - hy, v1x, v1y)
    swing_leg_about_hip = m * _cross(p2x - hx, p2y - hy, v2x, v2y)
    return about_stance_foot, about_swing_foot, stance_leg_about_hip, swing_leg_about_hip


@njit(cache=True)
def heel_strike_rates(th1, th2, dth1, dth2, p):
    """Post-impact leg rates (new stance, new swing) of the plastic heel strike (thesis eq. 3.16–3.17).

    Conserved: the whole walker's angular momentum about the landing foot, and the trailing leg's angular momentum
    about the hip. Derived here from the point-mass momenta directly: the thesis' printed Q⁺/Q⁻ matrices carry
    typos. After the impact the new stance leg is the old swing leg (angle θ2) and the new swing leg the old stance
    leg (θ1); in the new coordinates the landing foot is the origin and the old stance foot is the swing foot.
    """
    _, h_foot, h_trail, _ = _impact_momenta(th1, th2, dth1, dth2, p)
    return _post_impact_rates(th1, th2, h_foot, h_trail, p)


@njit(cache=True, inline='always')
def _post_impact_rates(th1, th2, h_foot, h_trail, p):
    """The new rates (new stance, new swing) whose momenta about the landing foot and the hip are ``h_foot`` and
    ``h_trail`` (``heel_strike_rates``)."""
    # The post-impact momenta are linear in the new rates (w1, w2): build the 2x2 map column by column.
    a11, _, _, a21 = _impact_momenta(th2, th1, 1.0, 0.0, p)
    a12, _, _, a22 = _impact_momenta(th2, th1, 0.0, 1.0, p)
    det = a11 * a22 - a12 * a21
    w1 = (h_foot * a22 - a12 * h_trail) / det
    w2 = (a11 * h_trail - a21 * h_foot) / det
    return w1, w2


@njit(cache=True)
def kinetic_energy(th1, th2, dth1, dth2, p):
    m11, m12, m22, _, _ = leg_dynamics(th1, th2, 0.0, 0.0, p)
    return 0.5 * (m11 * dth1 * dth1 + 2.0 * m12 * dth1 * dth2 + m22 * dth2 * dth2)


@njit(cache=True)
def potential_energy(th1, th2, p):
    """Gravitational energy relative to the stance ankle's height (thesis ch. 3.5)."""
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    gamma = p[SLOPE]
    return p[GRAVITY] * ((mh * L + m * a + m * L) * math.cos(th1 + gamma) - m * b * math.cos(th2 + gamma))


@njit(cache=True)
def centre_of_mass_x(th1, th2, p):
    """Horizontal (along-ground) position of the centre of mass relative to the stance ankle."""
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    s1, _ = sincos(th1)
    s2, _ = sincos(th2)
    return ((mh + m) * L * s1 + m * a * s1 - m * b * s2) / (mh + 2.0 * m)


# --- The moving stance foot (``foot_contact="slide_and_roll"``) ----------------------------------------------------


@njit(cache=True, inline='always')
def pivot_offset(pivot, p):
    """Position along the flat foot, from the ankle, of the point the foot rolls on: toe (+), heel (−), ankle (0)."""
    if pivot == PIVOT_TOE:
        return p[FOOT_TOE]
    if pivot == PIVOT_HEEL:
        return -p[FOOT_HEEL]
    return 0.0


@njit(cache=True, inline='always')
def ankle_kinematics(x, p):
    """Position (relative to where the ankle stood flat at the phase's start) and velocity of the stance ankle of
    the moving-foot phase: ``(A_x, A_y, Ȧ_x, Ȧ_y)``. The contact point c = ``FOOT_X`` + d0 slides with ``DFOOT_X``
    and the foot pitches by β about it, so A = c − d0 (cos β, −sin β) with d0 = ``pivot_offset``."""
    d0 = pivot_offset(x[PIVOT], p)
    sb, cb = math.sin(x[BETA]), math.cos(x[BETA])
    dbeta = x[DBETA]
    return (x[FOOT_X] + d0 - d0 * cb, d0 * sb, x[DFOOT_X] + d0 * sb * dbeta, d0 * cb * dbeta)


@njit(cache=True)
def moving_foot_solve(x, u, p, mat, vec):
    """Single support on a stance foot that slides, rolls on its toe or heel, or both: the accelerations
    ``(θ̈1, θ̈2, ẍ_c, β̈)`` and the ground reaction ``(F_x, F_y)`` at the contact point c.

    The legs' equations with the stance ankle A free (Lagrange, floating base):
        M θ̈ + m_A Ä + c + G = Q,   m_A = [[k c1, −k s1], [−m b c2, m b s2]],  k = (m_H + m) L + m a,
    with M, c, G and Q those of the fixed foot (module docstring), and the massless foot passes the ground reaction
    on to the ankle: F = m_tot Ä + Σ m a_i(θ̈) − m_tot g − F_push (linear momentum). The contact point c stays on
    the ground by construction; A = c − d0 (cos β, −sin β). The two extra unknowns are fixed by the phase:
    - sliding (σ = ``SLIDE_DIR`` ≠ 0): Coulomb friction opposes the slip, F_x = −μd σ F_y; sticking: ẍ_c = 0;
    - rolling (``PIVOT`` toe or heel): the massless foot's moment balance about the ankle puts the whole centre of
      pressure at the pivot, −d0 (cos β F_y + sin β F_x) = τ_ankle; flat: β̈ = 0.
    F is affine in the unknowns, so this is one 4 × 4 solve (``mat``, ``vec``: the caller's 5 × 5 and 5 scratch).
    """
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    mtot = mh + 2.0 * m
    k = (mh + m) * L + m * a
    dth1, dth2, dbeta = x[DTH_ST], x[DTH_SW], x[DBETA]
    s1, c1 = sincos(x[TH_ST])
    s2, c2 = sincos(x[TH_SW])
    m11, m12, m22, bias1, bias2 = _leg_dynamics_sc(s1, c1, s2, c2, dth1, dth2, p)
    d = -pivot_offset(x[PIVOT], p)  # A = c + d (cos β, −sin β)
    sb, cb = math.sin(x[BETA]), math.cos(x[BETA])
    # Ä = (ẍ_c + ex β̈ + e0x, ey β̈ + e0y)
    ex, ey = -d * sb, -d * cb
    e0x, e0y = -d * cb * dbeta * dbeta, d * sb * dbeta * dbeta
    gx, gy = _gravity_vector(p)
    push_x, push_y = u[U_PUSH_X], u[U_PUSH_Y]
    u_hip, u_ankle = u[U_HIP], u[U_STANCE_ANKLE]
    # F = (fx · z + fxc, fy · z + fyc) over z = (θ̈1, θ̈2, ẍ_c, β̈)
    fx0, fx1, fx2, fx3 = k * c1, -m * b * c2, mtot, mtot * ex
    fy0, fy1, fy2, fy3 = -k * s1, m * b * s2, 0.0, mtot * ey
    fxc = -k * s1 * dth1 * dth1 + m * b * s2 * dth2 * dth2 + mtot * e0x - mtot * gx - push_x
    fyc = -k * c1 * dth1 * dth1 + m * b * c2 * dth2 * dth2 + mtot * e0y - mtot * gy - push_y
    A = mat[:4, :4]
    r = vec[:4]
    A[0, 0], A[0, 1], A[0, 2], A[0, 3] = m11, m12, k * c1, k * (c1 * ex - s1 * ey)
    r[0] = u_ankle - u_hip + L * (c1 * push_x - s1 * push_y) - bias1 - k * (c1 * e0x - s1 * e0y)
    A[1, 0], A[1, 1], A[1, 2], A[1, 3] = m12, m22, -m * b * c2, m * b * (s2 * ey - c2 * ex)
    r[1] = u_hip - bias2 - m * b * (s2 * e0y - c2 * e0x)
    sigma = x[SLIDE_DIR]
    if sigma != 0.0:
        f = p[DYNAMIC_FRICTION] * sigma
        A[2, 0], A[2, 1], A[2, 2], A[2, 3] = fx0 + f * fy0, fx1 + f * fy1, fx2 + f * fy2, fx3 + f * fy3
        r[2] = -(fxc + f * fyc)
    else:
        A[2, 0], A[2, 1], A[2, 2], A[2, 3] = 0.0, 0.0, 1.0, 0.0
        r[2] = 0.0
    if x[PIVOT] != PIVOT_FLAT:
        A[3, 0], A[3, 1] = d * (cb * fy0 + sb * fx0), d * (cb * fy1 + sb * fx1)
        A[3, 2], A[3, 3] = d * (cb * fy2 + sb * fx2), d * (cb * fy3 + sb * fx3)
        r[3] = u_ankle - d * (cb * fyc + sb * fxc)
    else:
        A[3, 0], A[3, 1], A[3, 2], A[3, 3] = 0.0, 0.0, 0.0, 1.0
        r[3] = 0.0
    z = solve_in_place(A, r)
    z0, z1, z2, z3 = z[0], z[1], z[2], z[3]
    fx = fx0 * z0 + fx1 * z1 + fx2 * z2 + fx3 * z3 + fxc
    fy = fy0 * z0 + fy1 * z1 + fy2 * z2 + fy3 * z3 + fyc
    return z0, z1, z2, z3, fx, fy


@njit(cache=True, inline='always')
def moving_foot_rates(x, u, p, dd1, dd2, ddc, ddb, fx, fy, dx):
    """The moving-foot phase's vector field ``dx`` from ``moving_foot_solve``: the friction loss rate is −F_x ẋ_c
    = μd F_y |ẋ_c| while sliding, and the ankle's work counts the rate of the leg relative to the foot."""
    dx[TH_ST] = x[DTH_ST]
    dx[TH_SW] = x[DTH_SW]
    dx[BETA] = x[DBETA]
    dx[DTH_ST] = dd1
    dx[DTH_SW] = dd2
    dx[DBETA] = ddb
    dx[FOOT_X] = x[DFOOT_X]
    dx[DFOOT_X] = ddc
    dx[FRICTION_LOSS] = -fx * x[DFOOT_X]
    dx[WORK] = (max(0.0, u[U_STANCE_ANKLE] * (x[DTH_ST] - x[DBETA]))
                + max(0.0, u[U_HIP] * (x[DTH_SW] - x[DTH_ST])))


@njit(cache=True)
def contact_impact_rates(x, p, pivot, beta, mat, vec):
    """Rates (θ̇1, θ̇2, β̇) right after the stance foot takes a new contact that sticks (a plastic impact): flat
    (``pivot`` ``PIVOT_FLAT``: the rolling foot lands) or on its toe or heel at pitch ``beta`` (the other edge of a
    rolled foot touching down). The impulse passes through the massless foot to the legs as a force at the ankle
    along the line from the new contact (the ankle torque is finite), so it does no work on any motion the new
    contact allows: the generalised momenta of the new coordinates keep their values (Carnot: the kinetic energy
    can only drop). With the ankle velocity Ȧ = j β̇ after the impact, j = d0 (sin β, cos β), and m_A of
    ``moving_foot_solve``:
        [[M, m_A j], [(m_A j)ᵀ, m_tot |j|²]] (θ̇⁺, β̇⁺) = (M θ̇⁻ + m_A Ȧ⁻, j · (m_tot Ȧ⁻ + m_Aᵀ θ̇⁻)),
    the β row replaced by β̇⁺ = 0 for a flat foot."""
    s1, c1 = sincos(x[TH_ST])
    s2, c2 = sincos(x[TH_SW])
    m11, m12, m22, _, _ = _leg_dynamics_sc(s1, c1, s2, c2, 0.0, 0.0, p)
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    mtot = mh + 2.0 * m
    k = (mh + m) * L + m * a
    a1x, a1y, a2x, a2y = k * c1, -k * s1, -m * b * c2, m * b * s2
    _, _, vx, vy = ankle_kinematics(x, p)
    dth1, dth2 = x[DTH_ST], x[DTH_SW]
    d0 = pivot_offset(pivot, p)
    jx, jy = d0 * math.sin(beta), d0 * math.cos(beta)
    A = mat[:3, :3]
    r = vec[:3]
    A[0, 0], A[0, 1], A[0, 2] = m11, m12, a1x * jx + a1y * jy
    A[1, 0], A[1, 1], A[1, 2] = m12, m22, a2x * jx + a2y * jy
    r[0] = m11 * dth1 + m12 * dth2 + a1x * vx + a1y * vy
    r[1] = m12 * dth1 + m22 * dth2 + a2x * vx + a2y * vy
    if pivot == PIVOT_FLAT:
        A[2, 0], A[2, 1], A[2, 2] = 0.0, 0.0, 1.0
        r[2] = 0.0
    else:
        A[2, 0], A[2, 1], A[2, 2] = A[0, 2], A[1, 2], mtot * (jx * jx + jy * jy)
        r[2] = (jx * (mtot * vx + a1x * dth1 + a2x * dth2) + jy * (mtot * vy + a1y * dth1 + a2y * dth2))
    z = solve_in_place(A, r)
    return z[0], z[1], z[2]


@njit(cache=True)
def moving_foot_energy(x, p):
    """Kinetic plus potential energy in the moving-foot phase, the potential relative to the ground under the point
    where the stance ankle stood flat at the phase's start (so it is continuous with ``kinetic_energy`` +
    ``potential_energy`` of the fixed foot)."""
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    ax, ay, vx, vy = ankle_kinematics(x, p)
    dth1, dth2 = x[DTH_ST], x[DTH_SW]
    s1, c1 = sincos(x[TH_ST])
    s2, c2 = sincos(x[TH_SW])
    vhx, vhy = vx + L * c1 * dth1, vy - L * s1 * dth1
    v1x, v1y = vx + a * c1 * dth1, vy - a * s1 * dth1
    v2x, v2y = vhx - b * c2 * dth2, vhy + b * s2 * dth2
    kinetic = 0.5 * (mh * (vhx * vhx + vhy * vhy) + m * (v1x * v1x + v1y * v1y) + m * (v2x * v2x + v2y * v2y))
    gx, gy = _gravity_vector(p)
    mtot = mh + 2.0 * m
    return kinetic + potential_energy(x[TH_ST], x[TH_SW], p) - mtot * (gx * ax + gy * ay)


@njit(cache=True)
def moving_heel_strike_rates(th1, th2, dth1, dth2, vx, vy, p):
    """``heel_strike_rates`` with the stance ankle moving at (``vx``, ``vy``) before the impact: each conserved
    momentum gains the part of the ankle's velocity, m_tot (r_com − r_foot) × Ȧ about the landing foot and
    m (r_1 − r_hip) × Ȧ for the trailing leg about the hip (the positions relative to the stance ankle)."""
    _, h_foot, h_trail, _ = _impact_momenta(th1, th2, dth1, dth2, p)
    mh, m, L, a = p[HIP_MASS], p[LEG_MASS], p[LEG_LENGTH], p[LEG_COM]
    b = L - a
    s1, c1 = sincos(th1)
    s2, c2 = sincos(th2)
    hx, hy = L * s1, L * c1
    fx, fy = hx - L * s2, hy - L * c2
    sum_x = mh * hx + m * a * s1 + m * (hx - b * s2) - (mh + 2.0 * m) * fx  # Σ m (r_i − r_foot)
    sum_y = mh * hy + m * a * c1 + m * (hy - b * c2) - (mh + 2.0 * m) * fy
    h_foot += _cross(sum_x, sum_y, vx, vy)
    h_trail += m * _cross((a - L) * s1, (a - L) * c1, vx, vy)
    return _post_impact_rates(th1, th2, h_foot, h_trail, p)

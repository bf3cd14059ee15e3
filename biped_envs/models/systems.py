"""The continuous systems the integrator knows, each with its vector field and its guard (event) functions.

A guard is a smooth function of the state that is non-negative while nothing happens; an event is a crossing of
a guard from ``>= 0`` to ``< 0`` at which ``guard_active_in`` holds. Numba cannot cache a kernel that receives another
function as an argument, so the systems are dispatched by an integer id rather than passed around.
"""

from __future__ import annotations

import math

from numba import njit

from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DFOOT_X,
    DTH_ST,
    DTH_SW,
    FOOT_X,
    FRICTION_LOSS,
    PIVOT,
    PIVOT_FLAT,
    PIVOT_HEEL,
    PIVOT_TOE,
    SLIDE_DIR,
    TH_ST,
    TH_SW,
    U_STANCE_ANKLE,
    WORK,
    ankle_kinematics,
    moving_foot_rates,
    moving_foot_solve,
    push_off_rates,
    push_off_reactions_from,
    push_off_slide_accel,
    push_off_slide_rates,
    push_off_solve_in,
    single_support_accel_sc,
    single_support_rates,
    single_support_reaction,
    single_support_reaction_sc,
)
from biped_envs.models.params import (
    FOOT_HEEL,
    FOOT_TOE,
    FRICTION,
    GRAVITY,
    HIP_MASS,
    LEG_LENGTH,
    LEG_MASS,
    RW_SPOKES,
)
from biped_envs.models.rimless_wheel import rimless_wheel_rhs
from biped_envs.models.simplest_walker import simplest_walker_rhs
from biped_envs.models.trig import sincos

SINGLE_SUPPORT = 0
PUSH_OFF = 1
SIMPLEST_WALKER = 2
RIMLESS_WHEEL = 3
MOVING_FOOT = 4  # single support on a sliding and/or rolling stance foot (``compass_gait.moving_foot_solve``)

MAX_GUARDS = 8

# The entries of the state vector each system moves (its vector field is zero in the others, which the integrator
# therefore carries over unchanged instead of integrating).
SINGLE_SUPPORT_ACTIVE = (TH_ST, TH_SW, DTH_ST, DTH_SW, WORK)
PUSH_OFF_ACTIVE = (TH_ST, TH_SW, BETA, DTH_ST, DTH_SW, DBETA, WORK, FOOT_X, DFOOT_X, FRICTION_LOSS)
SIMPLEST_WALKER_ACTIVE = (TH_ST, TH_SW, DTH_ST, DTH_SW)
RIMLESS_WHEEL_ACTIVE = (TH_ST, DTH_ST)
MOVING_FOOT_ACTIVE = (TH_ST, TH_SW, BETA, DTH_ST, DTH_SW, DBETA, WORK, FOOT_X, DFOOT_X, FRICTION_LOSS)

# Guards of single support.
HEEL_STRIKE = 0  # the swing foot lands ahead of the stance foot
BACK_LANDING = 1  # the swing foot lands behind it while the walker rolls back
HIP_GROUND = 2
LIFT_OFF = 3  # the stance foot's normal force vanishes
SLIP = 4  # the stance foot's reaction leaves the friction cone
ZMP_TOE = 5  # the centre of pressure would pass the toe
ZMP_HEEL = 6  # ... or the heel
N_SINGLE_GUARDS = 7
# The moving-foot phase has the same guards with the same indices, where its phase changes them: HEEL_STRIKE and
# BACK_LANDING are the swing ankle's height while the stance foot is rolled; SLIP is σ ẋ_c while the foot slides
# (the slip velocity returning to zero: STICK), the pivot's friction cone while it rolls without sliding; ZMP_TOE
# and ZMP_HEEL are the centre of pressure while the foot is flat and the pitch β (the foot landing flat again) while
# it rolls on that edge.
STICK = SLIP

# Guards of the four-bar double support (rear foot on its toe).
TOE_OFF = 0  # the rear toe's normal force vanishes: the rear leg starts to swing
HEEL_DOWN = 1  # the rear heel comes back to the ground: the walker stands on two flat feet
FRONT_LIFT_OFF = 2
FRONT_SLIP = 3
TOE_SLIP = 4
FRONT_ZMP_TOE = 5
FRONT_ZMP_HEEL = 6
N_PUSH_OFF_GUARDS = 7

# The toe's friction is judged only while it carries a real load: as it unloads at toe-off the normal force goes
# to zero before the tangential one does, and that instant of sliding is not a fall.
TOE_SLIP_MIN_LOAD = 0.05  # fraction of the walker's weight


@njit(cache=True, inline='always')
def n_guards(system):
    if system == SINGLE_SUPPORT or system == MOVING_FOOT:
        return N_SINGLE_GUARDS
    if system == PUSH_OFF:
        return N_PUSH_OFF_GUARDS
    return 2


@njit(cache=True, inline='always')
def rhs_in(system, x, u, p, dx, mat, vec):
    """The vector field of ``system`` at ``x`` under inputs ``u``: only the active entries of ``dx`` are written
    (``*_ACTIVE``), and the KKT solves use the scratch ``mat`` (5 × 5) and ``vec`` (5) instead of allocating."""
    if system == SINGLE_SUPPORT:
        s1, c1 = sincos(x[TH_ST])
        s2, c2 = sincos(x[TH_SW])
        dd1, dd2 = single_support_accel_sc(x, u, p, s1, c1, s2, c2)
        single_support_rates(x, u, dd1, dd2, dx)
    elif system == PUSH_OFF:
        dd1, dd2, ddb, toe_x, toe_y = push_off_solve_in(x, u, p, mat, vec)
        push_off_rates(x, u, dd1, dd2, ddb, dx)
        _push_off_slide_rates(x, u, p, dd1, dd2, ddb, toe_x, toe_y, dx)
    elif system == MOVING_FOOT:
        _moving_foot_rhs(x, u, p, dx, mat, vec)
    elif system == SIMPLEST_WALKER:
        simplest_walker_rhs(x, p, dx)
    else:
        rimless_wheel_rhs(x, p, dx)


@njit(cache=True, inline='always')
def _push_off_slide_rates(x, u, p, dd1, dd2, ddb, toe_x, toe_y, dx):
    """The four-bar's sliding front foot entries of ``dx`` (zero while it sticks: the rigid four-bar)."""
    if x[SLIDE_DIR] != 0.0:
        ffy = push_off_reactions_from(x, u, p, dd1, dd2, toe_x, toe_y)[1]
        push_off_slide_rates(x, push_off_slide_accel(x, p, dd1, dd2, ddb), ffy, p, dx)
    else:
        dx[FOOT_X] = dx[DFOOT_X] = dx[FRICTION_LOSS] = 0.0


@njit(cache=True, inline='always')
def _moving_foot_rhs(x, u, p, dx, mat, vec):
    dd1, dd2, ddc, ddb, fx, fy = moving_foot_solve(x, u, p, mat, vec)
    moving_foot_rates(x, u, p, dd1, dd2, ddc, ddb, fx, fy, dx)
    return fx, fy


@njit(cache=True, inline='always')
def _moving_foot_guards(x, u, p, fx, fy, g):
    """The guards of the moving-foot phase (see ``STICK``) from its ground reaction."""
    th1, th2 = x[TH_ST], x[TH_SW]
    pivot = x[PIVOT]
    s1, c1 = sincos(th1)
    _, c2 = sincos(th2)
    _, ay, _, _ = ankle_kinematics(x, p)
    L = p[LEG_LENGTH]
    if pivot == PIVOT_FLAT:
        g[HEEL_STRIKE] = -(th1 + th2)
        g[BACK_LANDING] = th1 + th2
    else:
        g[HEEL_STRIKE] = g[BACK_LANDING] = ay + L * (c1 - c2)
    g[HIP_GROUND] = ay + L * c1
    g[LIFT_OFF] = fy
    if x[SLIDE_DIR] != 0.0:
        g[STICK] = x[SLIDE_DIR] * x[DFOOT_X]
    else:
        g[SLIP] = p[FRICTION] * fy - abs(fx)
    u_ankle = u[U_STANCE_ANKLE]
    g[ZMP_TOE] = p[FOOT_TOE] * fy + u_ankle if pivot == PIVOT_FLAT else (x[BETA] if pivot == PIVOT_TOE else 1.0)
    g[ZMP_HEEL] = p[FOOT_HEEL] * fy - u_ankle if pivot == PIVOT_FLAT else (-x[BETA] if pivot == PIVOT_HEEL else 1.0)


@njit(cache=True, inline='always')
def guards_and_rhs(system, x, u, p, g, dx, mat, vec):
    """``guards_in`` into ``g`` and ``rhs_in`` into ``dx`` at one state: the guards of the walker need the
    accelerations (the ground reactions do), so the two share them, and the sines and cosines."""
    if system == SINGLE_SUPPORT:
        th1, th2 = x[TH_ST], x[TH_SW]
        s1, c1 = sincos(th1)
        s2, c2 = sincos(th2)
        dd1, dd2 = single_support_accel_sc(x, u, p, s1, c1, s2, c2)
        single_support_rates(x, u, dd1, dd2, dx)
        g[HEEL_STRIKE] = -(th1 + th2)
        g[BACK_LANDING] = th1 + th2
        g[HIP_GROUND] = c1
        fx, fy = single_support_reaction_sc(x, u, p, s1, c1, s2, c2, dd1, dd2)
        _contact_guards(fx, fy, u[U_STANCE_ANKLE], p, g, LIFT_OFF)
    elif system == PUSH_OFF:
        dd1, dd2, ddb, toe_x, toe_y = push_off_solve_in(x, u, p, mat, vec)
        push_off_rates(x, u, dd1, dd2, ddb, dx)
        ffx, ffy, tx, ty = push_off_reactions_from(x, u, p, dd1, dd2, toe_x, toe_y)
        _push_off_slide_rates(x, u, p, dd1, dd2, ddb, toe_x, toe_y, dx)
        _push_off_guards(x, u, p, ffx, ffy, tx, ty, g)
    elif system == MOVING_FOOT:
        fx, fy = _moving_foot_rhs(x, u, p, dx, mat, vec)
        _moving_foot_guards(x, u, p, fx, fy, g)
    else:
        guards_in(system, x, u, p, g, mat, vec)
        rhs_in(system, x, u, p, dx, mat, vec)


@njit(cache=True, inline='always')
def guard_value(system, index, x, u, p, g, mat, vec):
    """Guard ``index`` of ``system`` at ``x`` (``g``: scratch for all of them): the geometric guards of single
    support without the dynamics the contact guards need."""
    if system == SINGLE_SUPPORT and index < LIFT_OFF:
        th1, th2 = x[TH_ST], x[TH_SW]
        if index == HEEL_STRIKE:
            return -(th1 + th2)
        if index == BACK_LANDING:
            return th1 + th2
        return sincos(th1)[1]
    guards_in(system, x, u, p, g, mat, vec)
    return g[index]


@njit(cache=True, inline='always')
def _push_off_guards(x, u, p, ffx, ffy, tx, ty, g):
    g[TOE_OFF] = ty
    g[HEEL_DOWN] = x[BETA]
    g[FRONT_LIFT_OFF] = ffy
    # While the front foot slides (foot_contact "slide_and_roll"), FRONT_SLIP is its stick guard σ ẋ_A.
    g[FRONT_SLIP] = x[SLIDE_DIR] * x[DFOOT_X] if x[SLIDE_DIR] != 0.0 else p[FRICTION] * ffy - abs(ffx)
    g[TOE_SLIP] = p[FRICTION] * ty - abs(tx)
    g[FRONT_ZMP_TOE] = p[FOOT_TOE] * ffy + u[U_STANCE_ANKLE]
    g[FRONT_ZMP_HEEL] = p[FOOT_HEEL] * ffy - u[U_STANCE_ANKLE]


@njit(cache=True, inline='always')
def _contact_guards(fx, fy, ankle_torque, p, g, offset):
    g[offset] = fy
    g[offset + 1] = p[FRICTION] * fy - abs(fx)
    g[offset + 2] = p[FOOT_TOE] * fy + ankle_torque
    g[offset + 3] = p[FOOT_HEEL] * fy - ankle_torque


@njit(cache=True, inline='always')
def guards_in(system, x, u, p, g, mat, vec):
    """Fill ``g`` with the guard values of ``system`` at state ``x`` under inputs ``u``; the KKT solves use the
    scratch ``mat`` (5 × 5) and ``vec`` (5)."""
    th1, th2 = x[TH_ST], x[TH_SW]
    if system == SINGLE_SUPPORT:
        g[HEEL_STRIKE] = -(th1 + th2)
        g[BACK_LANDING] = th1 + th2
        g[HIP_GROUND] = sincos(th1)[1]
        fx, fy = single_support_reaction(x, u, p)
        _contact_guards(fx, fy, u[U_STANCE_ANKLE], p, g, LIFT_OFF)
    elif system == PUSH_OFF:
        dd1, dd2, _, toe_x, toe_y = push_off_solve_in(x, u, p, mat, vec)
        ffx, ffy, tx, ty = push_off_reactions_from(x, u, p, dd1, dd2, toe_x, toe_y)
        _push_off_guards(x, u, p, ffx, ffy, tx, ty, g)
    elif system == MOVING_FOOT:
        _, _, _, _, fx, fy = moving_foot_solve(x, u, p, mat, vec)
        _moving_foot_guards(x, u, p, fx, fy, g)
    elif system == SIMPLEST_WALKER:
        g[0] = -(th1 + th2)
        g[1] = math.cos(th1)
    else:
        half = math.pi / p[RW_SPOKES]
        g[0] = half - th1
        g[1] = th1 + half


@njit(cache=True, inline='always')
def guard_active_in(system, index, x, u, p, mat, vec):
    """Whether a crossing of guard ``index`` at state ``x`` is an event (rather than, say, foot scuffing); the
    scratch as ``guards_in``'s."""
    if system == SINGLE_SUPPORT or system == SIMPLEST_WALKER:
        if index == HEEL_STRIKE:
            # Past mid-stance the swing foot is ahead; earlier crossings are the scuffing the thesis ignores.
            return x[TH_ST] > 0.0
        if system == SINGLE_SUPPORT and index == BACK_LANDING:
            return x[TH_ST] < 0.0 and x[DTH_ST] < 0.0
        return True
    if system == MOVING_FOOT:
        # As in single support, and the swing ankle on the side it lands on (with a rolled stance foot the height
        # guard also crosses where the swing foot scuffs).
        if index == HEEL_STRIKE:
            return x[TH_ST] > 0.0 and x[TH_SW] < x[TH_ST]
        if index == BACK_LANDING:
            return x[TH_ST] < 0.0 and x[DTH_ST] < 0.0 and x[TH_SW] > x[TH_ST]
        return True
    if system == PUSH_OFF and index == TOE_SLIP:
        dd1, dd2, _, toe_x, toe_y = push_off_solve_in(x, u, p, mat, vec)
        _, _, _, ty = push_off_reactions_from(x, u, p, dd1, dd2, toe_x, toe_y)
        return ty > TOE_SLIP_MIN_LOAD * (p[HIP_MASS] + 2.0 * p[LEG_MASS]) * p[GRAVITY]
    return True

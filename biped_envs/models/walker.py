"""The hybrid compass-gait walker with feet: one control step through every phase change it meets.

Phases (``MODE``):
- ``SINGLE``: one flat foot on the ground, 2 degrees of freedom (``compass_gait.single_support_rhs``).
- ``PUSH_OFF``: both feet down, the rear one rotating about its toe: the four-bar, 1 degree of freedom.
- ``REST``: standing still on two flat feet. The two legs and the ground form a rigid triangle, so nothing moves
  until the torques unload a foot or push the rear centre of pressure past its toe.
- ``FALLEN``: absorbing.

Transitions, all located exactly inside the control step:
- heel strike (swing foot lands ahead, past mid-stance): plastic impact, legs swap, single support continues on the
  new leg. If the trailing foot would be driven into the ground by the impact, both feet stay down: the rigid
  triangle absorbs all motion and the walker comes to ``REST``.
- the swing foot lands behind while the walker rolls back (back landing): the mirror image of a heel strike, so the
  same impact law on the mirrored state (x → −x: every angle and rate changes sign). Single support continues on
  the landing foot, rolling back, if the front foot leaves the ground; ``REST`` if the impact would drive it in.
  A back landing is not a step (``STEPS`` counts heel strikes ahead).
- ``REST`` → ``PUSH_OFF`` when the rear ankle torque would move the rear centre of pressure past the toe;
  ``REST`` → ``SINGLE`` when a foot's normal force vanishes (the controller lifts it).
- ``PUSH_OFF`` → ``SINGLE`` when the rear toe's normal force reaches zero; → ``REST`` when the rear heel comes down.
- falls: hip on the ground, a stance foot lifting off, a contact leaving its friction cone (|F_x| > μ F_y), the
  centre of pressure leaving a foot, or a non-finite state.

The walker's complete state is one float array (``N_WALKER``), so a batch of walkers is a 2-D array.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DTH_ST,
    DTH_SW,
    N_STATE,
    TH_ST,
    TH_SW,
    TOE_X,
    U_STANCE_ANKLE,
    U_TRAILING_ANKLE,
    heel_strike_rates,
    push_off_reactions_from,
    push_off_solve_in,
    rest_reactions,
    single_support_reaction,
)
from biped_envs.models.integrator import (
    DIVERGED,
    NO_EVENT,
    WS_G0,
    WS_MAT,
    WS_VEC,
    integrate_prepared,
    new_workspace,
    prepare,
)
from biped_envs.models.params import FOOT_HEEL, FOOT_TOE, FRICTION, LEG_LENGTH
from biped_envs.models import systems as sy
from biped_envs.models.trig import sincos

# Phases.
SINGLE = 0
PUSH_OFF = 1
REST = 2
FALLEN = 3

# Fall reasons (``FALL_REASONS[code]`` is the string reported in ``info``).
NOT_FALLEN = 0
FELL_HIP_GROUND = 1
FELL_LIFT_OFF = 2
FELL_SLIP = 3
FELL_ZMP = 4
FELL_DIVERGED = 5
FALL_REASONS = ("", "hip_ground", "lift_off", "slip", "zmp", "diverged")

# Layout of the walker array: the integrated state first, then the discrete bookkeeping.
MODE = N_STATE
STANCE_X = N_STATE + 1  # stance ankle position along the ground
STEPS = N_STATE + 2  # heel strikes since reset
STANCE_LEG = N_STATE + 3  # which physical leg (0 or 1) is the stance leg, for rendering
FALL_REASON = N_STATE + 4
POST_IMPACT = N_STATE + 5  # four entries: the state right after the last heel strike
HEEL_STRUCK = N_STATE + 9  # a heel strike happened during the last control step
SLIPPED = N_STATE + 10  # a contact left its friction cone during the last control step
N_WALKER = N_STATE + 11

# A control step may contain several phase changes (e.g. toe-off then a quick heel strike); this bounds them so
# that a chattering sequence cannot stall the step.
MAX_EVENTS_PER_STEP = 16


def new_walker_state() -> np.ndarray:
    state = np.zeros(N_WALKER)
    state[POST_IMPACT:POST_IMPACT + 4] = np.nan
    return state


@njit(cache=True)
def _fall(s, reason):
    s[MODE] = FALLEN
    s[FALL_REASON] = reason
    if reason == FELL_SLIP:
        s[SLIPPED] = 1.0


@njit(cache=True)
def come_to_rest(s):
    s[MODE] = REST
    s[BETA] = 0.0
    s[DTH_ST] = 0.0
    s[DTH_SW] = 0.0
    s[DBETA] = 0.0


@njit(cache=True)
def _swing_ankle_x(s, p):
    """Position along the ground of the swing leg's ankle (on two feet: the rear one) from the stance ankle."""
    L = p[LEG_LENGTH]
    return L * (sincos(s[TH_ST])[0] - sincos(s[TH_SW])[0])


@njit(cache=True)
def _swap_legs(s, p):
    """Make the swing leg the stance leg (the configuration is unchanged; the stance ankle moves)."""
    s[STANCE_X] += _swing_ankle_x(s, p)
    th1, dth1 = s[TH_ST], s[DTH_ST]
    s[TH_ST], s[DTH_ST] = s[TH_SW], s[DTH_SW]
    s[TH_SW], s[DTH_SW] = th1, dth1
    s[STANCE_LEG] = 1.0 - s[STANCE_LEG]


@njit(cache=True)
def _impact(s, p, direction):
    """The plastic impact of the swing foot landing ahead (``direction`` 1) or behind (−1, the walker rolling back:
    the heel strike seen in a mirror, every angle and rate negated; the impact law holds whatever the direction of
    travel). The landing foot becomes the stance foot. Returns whether the other foot leaves the ground: its normal
    velocity just after the impact is L sin α (w1 + w2) in the landing direction (α the half inter-leg angle)."""
    w1, w2 = heel_strike_rates(direction * s[TH_ST], direction * s[TH_SW], direction * s[DTH_ST],
                               direction * s[DTH_SW], p)
    _swap_legs(s, p)
    s[DTH_ST] = direction * w1
    s[DTH_SW] = direction * w2
    return w1 + w2 > 0.0


@njit(cache=True)
def _heel_strike(s, p):
    lifts = _impact(s, p, 1.0)
    s[STEPS] += 1.0
    s[HEEL_STRUCK] = 1.0
    s[POST_IMPACT] = s[TH_ST]
    s[POST_IMPACT + 1] = s[TH_SW]
    s[POST_IMPACT + 2] = s[DTH_ST]
    s[POST_IMPACT + 3] = s[DTH_SW]
    # If the trailing foot's normal velocity is not upward it stays on the ground and the double-support impact
    # stops the walker.
    if not lifts:
        come_to_rest(s)


@njit(cache=True)
def _back_landing(s, p):
    """A swing foot landing behind the rolling-back walker: the mirrored heel strike. Not a step."""
    if not _impact(s, p, -1.0):  # the front foot would be driven into the ground: both feet stay down
        come_to_rest(s)


@njit(cache=True, _nrt=False)
def _leave_rest(s, u, p):
    """Apply the statics of standing on two flat feet; returns True if the walker stays at rest."""
    ffx, ffy, rfx, rfy = rest_reactions(s, u, p)
    mu, heel, toe = p[FRICTION], p[FOOT_HEEL], p[FOOT_TOE]
    if rfy <= 0.0:  # the rear foot is unloaded: it lifts and the walker stands on the front foot
        s[MODE] = SINGLE
        return False
    rear_cop_times_n = -u[U_TRAILING_ANKLE]
    # Before the front foot's unloading: a rear foot that cannot stay flat turns about its toe whatever the front
    # foot does, and the four-bar's dynamics decide whether the front foot then lifts.
    if rear_cop_times_n > toe * rfy:  # the rear centre of pressure would pass the toe: the heel rises
        s[MODE] = PUSH_OFF
        s[BETA] = 0.0
        s[DBETA] = 0.0
        s[TOE_X] = _swing_ankle_x(s, p) + toe
        return False
    if ffy <= 0.0:  # the front foot lifts: the rear leg becomes the stance leg
        _swap_legs(s, p)
        s[MODE] = SINGLE
        return False
    if abs(ffx) > mu * ffy or abs(rfx) > mu * rfy:
        _fall(s, FELL_SLIP)
        return False
    if not (-heel * ffy <= -u[U_STANCE_ANKLE] <= toe * ffy):
        _fall(s, FELL_ZMP)
        return False
    if rear_cop_times_n < -heel * rfy:
        _fall(s, FELL_ZMP)
        return False
    return True


@njit(cache=True, _nrt=False)
def _violated_at_start(system, x, u, p, g, mat, vec):
    """A contact guard already negative under the new inputs (``g``: the guards at ``x``) fires at the start of
    the step."""
    first = sy.LIFT_OFF if system == sy.SINGLE_SUPPORT else sy.TOE_OFF
    for j in range(first, sy.n_guards(system)):
        if system == sy.PUSH_OFF and j == sy.HEEL_DOWN:
            continue
        if g[j] < 0.0 and sy.guard_active_in(system, j, x, u, p, mat, vec):
            return j
    return NO_EVENT


@njit(cache=True)
def _apply_event(s, system, event, p):
    if event == DIVERGED:
        _fall(s, FELL_DIVERGED)
    elif system == sy.SINGLE_SUPPORT:
        if event == sy.HEEL_STRIKE:
            _heel_strike(s, p)
        elif event == sy.BACK_LANDING:
            _back_landing(s, p)
        elif event == sy.HIP_GROUND:
            _fall(s, FELL_HIP_GROUND)
        elif event == sy.LIFT_OFF:
            _fall(s, FELL_LIFT_OFF)
        elif event == sy.SLIP:
            _fall(s, FELL_SLIP)
        else:
            _fall(s, FELL_ZMP)
    else:
        if event == sy.TOE_OFF:
            s[MODE] = SINGLE
            s[BETA] = 0.0
            s[DBETA] = 0.0
        elif event == sy.HEEL_DOWN:
            come_to_rest(s)
        elif event == sy.FRONT_LIFT_OFF:
            _fall(s, FELL_LIFT_OFF)
        elif event == sy.FRONT_SLIP or event == sy.TOE_SLIP:
            _fall(s, FELL_SLIP)
        else:
            _fall(s, FELL_ZMP)


@njit(cache=True)
def walker_step(s, u, p, dt, max_substep):
    """Advance the walker array ``s`` in place by one control step ``dt`` under the held inputs ``u``."""
    walker_step_ws(s, u, p, dt, max_substep, new_workspace())


@njit(cache=True, _nrt=False)
def walker_step_ws(s, u, p, dt, max_substep, ws):
    """``walker_step`` with the scratch ``ws`` (``integrator.new_workspace``), which a batch makes once."""
    s[HEEL_STRUCK] = 0.0
    s[SLIPPED] = 0.0
    x = s[:N_STATE]  # integrated in place
    t_left = dt
    for _ in range(MAX_EVENTS_PER_STEP):
        mode = int(s[MODE])
        if mode == FALLEN or t_left <= 0.0:
            return
        if mode == REST:
            if _leave_rest(s, u, p):
                return
            continue
        system = sy.SINGLE_SUPPORT if mode == SINGLE else sy.PUSH_OFF
        prepare(system, x, u, p, ws)
        event = _violated_at_start(system, x, u, p, ws[WS_G0], ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
        elapsed = 0.0
        if event == NO_EVENT:
            elapsed, event = integrate_prepared(system, x, u, p, t_left, max_substep, x, ws)
        t_left -= elapsed
        if event == NO_EVENT:
            return
        _apply_event(s, system, event, p)


@njit(cache=True, inline='always')
def single_support_zmp(normal_force, ankle_torque, p):
    """(ZMP relative to the stance ankle, inside the foot) in single support from the stance foot's normal force."""
    if normal_force <= 0.0:
        return 0.0, False
    z = -ankle_torque / normal_force
    return z, -p[FOOT_HEEL] <= z <= p[FOOT_TOE]


@njit(cache=True)
def contact_summary(s, u, p):
    """(ZMP relative to the stance ankle, ZMP inside the support polygon) at the walker's current state.

    The ZMP is the centre of pressure of all foot contacts; with massless feet at ground level a foot's centre of
    pressure is −τ_ankle / N from its ankle. When no foot carries load (airborne, fallen) it is reported as 0
    with ``False``, so that observations and infos stay finite.
    """
    return contact_summary_ws(s, u, p, new_workspace())


@njit(cache=True, _nrt=False)
def contact_summary_ws(s, u, p, ws):
    """``contact_summary`` with the scratch ``ws`` (``integrator.new_workspace``)."""
    mode = int(s[MODE])
    heel, toe = p[FOOT_HEEL], p[FOOT_TOE]
    tau_front = u[U_STANCE_ANKLE]
    if mode == SINGLE:
        _, fy = single_support_reaction(s, u, p)
        return single_support_zmp(fy, tau_front, p)
    if mode == PUSH_OFF:
        dd1, dd2, _, toe_x, toe_y = push_off_solve_in(s, u, p, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
        _, ffy, _, ty = push_off_reactions_from(s, u, p, dd1, dd2, toe_x, toe_y)
        total = ffy + ty
        if total <= 0.0:
            return 0.0, False
        z = (-tau_front + ty * s[TOE_X]) / total
        return z, s[TOE_X] <= z <= toe
    if mode == REST:
        _, ffy, _, rfy = rest_reactions(s, u, p)
        total = ffy + rfy
        if total <= 0.0:
            return 0.0, False
        rear = _swing_ankle_x(s, p)
        z = (-tau_front - u[U_TRAILING_ANKLE] + rfy * rear) / total
        return z, rear - heel <= z <= toe
    return 0.0, False

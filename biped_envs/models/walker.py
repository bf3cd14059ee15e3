"""The hybrid compass-gait walker with feet: one control step through every phase change it meets.

Phases (``MODE``):
- ``SINGLE``: one flat foot on the ground, 2 degrees of freedom (``compass_gait.single_support_accel``).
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

With ``foot_contact="slide_and_roll"`` (``params.FOOT_CONTACT``) a single-support stance foot whose reaction
leaves its static friction cone, or whose centre of pressure would pass its toe or heel, does not fall: it enters
- ``MOVING``: single support on a stance foot that slides (Coulomb friction μd F_y against the slip) and/or rolls on
  its toe or heel (``compass_gait.moving_foot_solve``; 3 or 4 degrees of freedom). Its events:
  - stick: the slip velocity returns to zero. The foot sticks if the reaction that sticking needs lies in the
    static cone, else it slides on the other way. No impact: the velocity is continuous.
  - the friction cone of a rolling, sticking foot's pivot is left: it starts to slide as well;
  - a rolling foot's pitch returns to zero: it lands flat, a plastic impact that stops the ankle
    (``compass_gait.contact_impact_rates``), and sticks; single support (``SINGLE``) goes on from there;
  - the edge a rolled foot stands on unloads (its normal force reaches zero: the ankle torque turns the foot the
    other way): the foot turns about its ankle onto its other edge, a plastic impact there (``_switch_edge``);
  - heel strike and back landing as in ``SINGLE``, the conserved momenta counting the moving ankle's velocity
    (``compass_gait.moving_heel_strike_rates``); the landing foot sticks flat. If the old stance foot does not
    leave the ground the walker comes to rest on two flat feet (a rolled foot drops flat: a simplification).
  Falls are then only real ones: the hip on the ground, the stance foot lifting off (a flat foot's normal force, or
  both edges of a rolled one, unloaded), a non-finite state.
In the four-bar (``PUSH_OFF``) the front foot slides too (``compass_gait.push_off_solve``: its ankle is free along
the ground, its reaction on the cone's edge, F_x = −μd σ F_y): slip onset and stick as in ``MOVING`` (the
``FRONT_SLIP`` guard); at toe-off a sliding front foot slides on in ``MOVING``, at heel-down it stops (``REST``).
A front foot that unloads lifts: the walker stands on the rear toe (``MOVING`` on the rear leg, ``_front_lifts``);
the lifted foot's landing ahead again is no step (``SWING_LEADS``).
Not yet: the rear toe sliding, the front foot rolling in the four-bar, and any sliding or rolling on two flat
feet (``REST``): those keep the rigid contact's falls.

The walker's complete state is one float array (``N_WALKER``), so a batch of walkers is a 2-D array.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DFOOT_X,
    DTH_ST,
    DTH_SW,
    FOOT_X,
    N_STATE,
    PIVOT,
    PIVOT_FLAT,
    PIVOT_HEEL,
    PIVOT_TOE,
    SLIDE_DIR,
    TH_ST,
    TH_SW,
    TOE_X,
    U_STANCE_ANKLE,
    U_TRAILING_ANKLE,
    ankle_kinematics,
    contact_impact_rates,
    heel_strike_rates,
    moving_foot_solve,
    moving_heel_strike_rates,
    pivot_offset,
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
from biped_envs.models.params import FOOT_CONTACT, FOOT_HEEL, FOOT_TOE, FRICTION, LEG_LENGTH, RIGID
from biped_envs.models import systems as sy
from biped_envs.models.trig import sincos

# Phases.
SINGLE = 0
PUSH_OFF = 1
REST = 2
FALLEN = 3
MOVING = 4  # single support on a sliding and/or rolling stance foot (foot_contact "slide_and_roll")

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
SWING_LEADS = N_STATE + 10  # the swing foot is the leading one (it lifted in front): its landing is no step
SLIPPED = N_STATE + 11  # a contact left its friction cone (rigid) or a foot slid (slide_and_roll) in the last step
SLID = N_STATE + 12  # distance the stance feet slid since reset, up to the start of the current sliding stretch
N_WALKER = N_STATE + 13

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
    s[SWING_LEADS] = 0.0
    s[BETA] = 0.0
    s[DTH_ST] = 0.0
    s[DTH_SW] = 0.0
    s[DBETA] = 0.0
    _stance_foot_flat(s)


@njit(cache=True, inline='always')
def _stance_foot_flat(s):
    """The stance foot flat and sticking (the moving-foot phase's entries at rest)."""
    s[DFOOT_X] = 0.0
    s[SLIDE_DIR] = 0.0
    s[PIVOT] = PIVOT_FLAT


@njit(cache=True)
def _settle_slide(s):
    """Move the contact point's displacement of the moving-foot phase into the stance position and the slid
    distance (within a stretch of one slip direction the displacement is monotone: its size is the distance)."""
    s[STANCE_X] += s[FOOT_X]
    s[SLID] += abs(s[FOOT_X])
    s[FOOT_X] = 0.0


@njit(cache=True)
def slip_distance(s):
    """Distance the stance feet have slid since reset."""
    return s[SLID] + abs(s[FOOT_X])


@njit(cache=True)
def _start_sliding(s, fx):
    """The stance foot starts to slide against the reaction ``fx`` that sticking would need (the walker pushes the
    ground the other way)."""
    s[MODE] = MOVING
    s[SLIDE_DIR] = -1.0 if fx > 0.0 else 1.0
    s[DFOOT_X] = 0.0
    s[SLIPPED] = 1.0


@njit(cache=True)
def _start_rolling(s, pivot):
    s[MODE] = MOVING
    s[PIVOT] = pivot
    s[BETA] = 0.0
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
def _moving_impact(s, p, direction):
    """``_impact`` from the moving-foot phase: the momenta count the stance ankle's velocity (mirrored for a back
    landing: x → −x), the stance position moves to where the ankle is, and the landing foot sticks flat. Returns
    whether the old stance foot leaves the ground (its ankle's normal velocity is upward)."""
    ax, _, vx, vy = ankle_kinematics(s, p)
    w1, w2 = moving_heel_strike_rates(direction * s[TH_ST], direction * s[TH_SW], direction * s[DTH_ST],
                                      direction * s[DTH_SW], direction * vx, vy, p)
    offset = ax - s[FOOT_X]  # the ankle's offset from the contact point of a rolled foot
    _settle_slide(s)
    s[STANCE_X] += offset
    _swap_legs(s, p)
    s[DTH_ST] = direction * w1
    s[DTH_SW] = direction * w2
    s[BETA] = 0.0
    s[DBETA] = 0.0
    _stance_foot_flat(s)
    s[MODE] = SINGLE
    # The old stance ankle, now the swing ankle, relative to the landing one: L (sin θ1 − sin θ2, cos θ1 − cos θ2).
    L = p[LEG_LENGTH]
    s1, _ = sincos(s[TH_ST])
    s2, _ = sincos(s[TH_SW])
    return -L * s1 * s[DTH_ST] + L * s2 * s[DTH_SW] > 0.0


@njit(cache=True)
def _heel_strike(s, p):
    lifts = _moving_impact(s, p, 1.0) if s[MODE] == MOVING else _impact(s, p, 1.0)
    if s[SWING_LEADS] == 0.0:
        s[STEPS] += 1.0
        s[HEEL_STRUCK] = 1.0
        s[POST_IMPACT] = s[TH_ST]
        s[POST_IMPACT + 1] = s[TH_SW]
        s[POST_IMPACT + 2] = s[DTH_ST]
        s[POST_IMPACT + 3] = s[DTH_SW]
    s[SWING_LEADS] = 0.0  # the feet are in their walking order again (both landed ahead of the other once)
    # If the trailing foot's normal velocity is not upward it stays on the ground and the double-support impact
    # stops the walker.
    if not lifts:
        come_to_rest(s)


@njit(cache=True)
def _back_landing(s, p):
    """A swing foot landing behind the rolling-back walker: the mirrored heel strike. Not a step."""
    lifts = _moving_impact(s, p, -1.0) if s[MODE] == MOVING else _impact(s, p, -1.0)
    s[SWING_LEADS] = 0.0
    if not lifts:  # the front foot would be driven into the ground: both feet stay down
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
        if p[FOOT_CONTACT] != RIGID:
            s[SWING_LEADS] = 1.0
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
    first = sy.TOE_OFF if system == sy.PUSH_OFF else sy.LIFT_OFF
    for j in range(first, sy.n_guards(system)):
        if system == sy.PUSH_OFF and j == sy.HEEL_DOWN:
            continue
        if g[j] < 0.0 and sy.guard_active_in(system, j, x, u, p, mat, vec):
            return j
    return NO_EVENT


@njit(cache=True, _nrt=False)
def _apply_event(s, u, system, event, p, ws):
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
        elif p[FOOT_CONTACT] == RIGID:
            _fall(s, FELL_SLIP if event == sy.SLIP else FELL_ZMP)
        elif event == sy.SLIP:
            _start_sliding(s, single_support_reaction(s, u, p)[0])
        else:
            _start_rolling(s, PIVOT_TOE if event == sy.ZMP_TOE else PIVOT_HEEL)
    elif system == sy.MOVING_FOOT:
        if event == sy.HEEL_STRIKE:
            _heel_strike(s, p)
        elif event == sy.BACK_LANDING:
            _back_landing(s, p)
        elif event == sy.HIP_GROUND:
            _fall(s, FELL_HIP_GROUND)
        elif event == sy.LIFT_OFF:
            if s[PIVOT] == PIVOT_FLAT:
                _fall(s, FELL_LIFT_OFF)
            else:
                _switch_edge(s, u, p, ws)
        elif event == sy.STICK and s[SLIDE_DIR] != 0.0:
            _stick(s, u, p, ws)
        elif event == sy.SLIP:  # a rolling foot's pivot leaves its cone
            s[SLIDE_DIR] = 0.0
            _start_sliding(s, _moving_reaction(s, u, p, ws)[0])
        elif s[PIVOT] == PIVOT_FLAT:  # a sliding foot's centre of pressure reaches its toe or heel
            _settle_slide(s)
            _start_rolling(s, PIVOT_TOE if event == sy.ZMP_TOE else PIVOT_HEEL)
        else:
            _land_flat(s, p, ws)
    else:
        if event == sy.TOE_OFF:
            # A sliding front foot slides on as the stance foot of the moving-foot phase.
            s[MODE] = SINGLE if s[SLIDE_DIR] == 0.0 else MOVING
            s[BETA] = 0.0
            s[DBETA] = 0.0
        elif event == sy.HEEL_DOWN:
            if s[SLIDE_DIR] != 0.0:
                _settle_four_bar_slide(s)
            come_to_rest(s)
        elif event == sy.FRONT_LIFT_OFF and p[FOOT_CONTACT] != RIGID:
            _front_lifts(s, p)
        elif event == sy.FRONT_LIFT_OFF:
            _fall(s, FELL_LIFT_OFF)
        elif event == sy.FRONT_SLIP and p[FOOT_CONTACT] != RIGID:
            if s[SLIDE_DIR] != 0.0:
                _four_bar_stick(s, u, p, ws)
            else:
                _start_sliding(s, _four_bar_reactions(s, u, p, ws)[0])
                s[MODE] = PUSH_OFF
        elif event == sy.FRONT_SLIP or event == sy.TOE_SLIP:
            _fall(s, FELL_SLIP)
        else:
            _fall(s, FELL_ZMP)


@njit(cache=True)
def _front_lifts(s, p):
    """The four-bar's front foot unloads: the walker stands on the rear toe, the moving-foot phase on the rear leg
    rolled on its toe, with the four-bar's pitch and rates (a contact that opens: no impact, the velocities are
    continuous). A sliding front foot's slide is settled first. The lifted front foot is the leading swing foot:
    its landing again is no step (``SWING_LEADS``)."""
    if s[SLIDE_DIR] != 0.0:
        _settle_four_bar_slide(s)
    toe_at = s[STANCE_X] + s[TOE_X]
    th1, dth1 = s[TH_ST], s[DTH_ST]
    s[TH_ST], s[DTH_ST] = s[TH_SW], s[DTH_SW]
    s[TH_SW], s[DTH_SW] = th1, dth1
    s[STANCE_LEG] = 1.0 - s[STANCE_LEG]
    s[STANCE_X] = toe_at - p[FOOT_TOE]  # where the rear ankle stands flat with its toe where it is
    s[FOOT_X] = 0.0
    s[DFOOT_X] = 0.0
    s[SLIDE_DIR] = 0.0
    s[PIVOT] = PIVOT_TOE
    s[MODE] = MOVING
    s[SWING_LEADS] = 1.0


@njit(cache=True, inline='always')
def _four_bar_reactions(s, u, p, ws):
    """Ground reactions (front x, front y, toe x, toe y) of the four-bar at ``s``."""
    dd1, dd2, _, toe_x, toe_y = push_off_solve_in(s, u, p, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
    return push_off_reactions_from(s, u, p, dd1, dd2, toe_x, toe_y)


@njit(cache=True)
def _settle_four_bar_slide(s):
    """``_settle_slide`` in the four-bar: the toe, which stays put, is then nearer the moved front ankle."""
    s[TOE_X] -= s[FOOT_X]
    _settle_slide(s)


@njit(cache=True, _nrt=False)
def _four_bar_stick(s, u, p, ws):
    """The four-bar's sliding front foot comes to rest relative to the ground: it sticks if the reaction that
    needs lies in the static cone, else it slides on the other way (``_stick`` of the moving-foot phase)."""
    _settle_four_bar_slide(s)
    s[DFOOT_X] = 0.0
    s[SLIDE_DIR] = 0.0
    fx, fy = _four_bar_reactions(s, u, p, ws)[:2]
    if abs(fx) > p[FRICTION] * fy:
        _start_sliding(s, fx)
        s[MODE] = PUSH_OFF


@njit(cache=True, inline='always')
def _moving_reaction(s, u, p, ws):
    """The ground reaction (F_x, F_y) of the moving-foot phase at ``s``."""
    _, _, _, _, fx, fy = moving_foot_solve(s, u, p, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
    return fx, fy


@njit(cache=True, _nrt=False)
def _stick(s, u, p, ws):
    """The slip velocity has returned to zero: the foot sticks if the reaction that needs lies inside the static
    cone (then a flat foot is back in plain single support), else it slides on the other way."""
    _settle_slide(s)
    s[DFOOT_X] = 0.0
    s[SLIDE_DIR] = 0.0
    fx, fy = _moving_reaction(s, u, p, ws)
    if abs(fx) > p[FRICTION] * fy:
        _start_sliding(s, fx)
    elif s[PIVOT] == PIVOT_FLAT:
        s[MODE] = SINGLE


@njit(cache=True, _nrt=False)
def _land_flat(s, p, ws):
    """The rolling stance foot lands flat (``compass_gait.contact_impact_rates``) and sticks."""
    w1, w2, _ = contact_impact_rates(s, p, PIVOT_FLAT, 0.0, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
    _settle_slide(s)
    s[DTH_ST] = w1
    s[DTH_SW] = w2
    s[BETA] = 0.0
    s[DBETA] = 0.0
    _stance_foot_flat(s)
    s[MODE] = SINGLE


@njit(cache=True, _nrt=False)
def _switch_edge(s, u, p, ws):
    """The edge a rolled foot stands on unloads (the ankle torque turns the foot the other way): the massless foot
    turns about the ankle until its other edge touches the ground, at once, and sticks there
    (``compass_gait.contact_impact_rates``); the ankle stays where it is. A walker that the other edge cannot
    carry either, or whose ankle is too high for it to reach, has lifted off."""
    d0 = pivot_offset(s[PIVOT], p)
    other = -s[PIVOT]
    d1 = pivot_offset(other, p)
    height = d0 * math.sin(s[BETA])
    if d1 == 0.0 or abs(height) >= abs(d1):
        _fall(s, FELL_LIFT_OFF)
        return
    beta = math.asin(height / d1)
    w1, w2, dbeta = contact_impact_rates(s, p, other, beta, ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
    _settle_slide(s)
    # The stance position is where the ankle stands flat: the new edge's contact lies under the ankle.
    s[STANCE_X] += (d0 - d0 * math.cos(s[BETA])) - (d1 - d1 * math.cos(beta))
    s[DTH_ST] = w1
    s[DTH_SW] = w2
    s[BETA] = beta
    s[DBETA] = dbeta
    s[DFOOT_X] = 0.0
    s[SLIDE_DIR] = 0.0
    s[PIVOT] = other
    if _moving_reaction(s, u, p, ws)[1] <= 0.0:
        _fall(s, FELL_LIFT_OFF)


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
        if mode == SINGLE:
            system = sy.SINGLE_SUPPORT
        elif mode == PUSH_OFF:
            system = sy.PUSH_OFF
            if s[SLIDE_DIR] != 0.0:
                s[SLIPPED] = 1.0
        else:
            system = sy.MOVING_FOOT
            if s[SLIDE_DIR] != 0.0:
                s[SLIPPED] = 1.0
        prepare(system, x, u, p, ws)
        event = _violated_at_start(system, x, u, p, ws[WS_G0], ws[WS_MAT:WS_MAT + 5, :5], ws[WS_VEC, :5])
        elapsed = 0.0
        if event == NO_EVENT:
            elapsed, event = integrate_prepared(system, x, u, p, t_left, max_substep, x, ws)
        t_left -= elapsed
        if event == NO_EVENT:
            return
        _apply_event(s, u, system, event, p, ws)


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
    if mode == MOVING:
        _, fy = _moving_reaction(s, u, p, ws)
        if s[PIVOT] == PIVOT_FLAT:
            return single_support_zmp(fy, tau_front, p)
        # On its toe or heel: the centre of pressure is at that edge, below the ankle by d0 cos β.
        return pivot_offset(s[PIVOT], p) * math.cos(s[BETA]), False
    if mode == PUSH_OFF:
        _, ffy, _, ty = _four_bar_reactions(s, u, p, ws)
        total = ffy + ty
        if total <= 0.0:
            return 0.0, False
        toe_x = s[TOE_X] - s[FOOT_X]  # from the (sliding) front ankle
        z = (-tau_front + ty * toe_x) / total
        return z, toe_x <= z <= toe
    if mode == REST:
        _, ffy, _, rfy = rest_reactions(s, u, p)
        total = ffy + rfy
        if total <= 0.0:
            return 0.0, False
        rear = _swing_ankle_x(s, p)
        z = (-tau_front - u[U_TRAILING_ANKLE] + rfy * rear) / total
        return z, rear - heel <= z <= toe
    return 0.0, False

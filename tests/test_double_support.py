"""Standing on two feet and the four-bar push-off (thesis ch. 5.1.4 and 6): statics, constraint, energy, events."""

import math

import numpy as np
import pytest

from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DFOOT_X,
    DTH_ST,
    DTH_SW,
    FOOT_X,
    FRICTION_LOSS,
    N_INPUT,
    N_STATE,
    PIVOT,
    PIVOT_TOE,
    SLIDE_DIR,
    TH_ST,
    TH_SW,
    TOE_X,
    U_HIP,
    U_PUSH_X,
    U_PUSH_Y,
    U_STANCE_ANKLE,
    U_TRAILING_ANKLE,
    WORK,
    ankle_kinematics,
    kinetic_energy,
    moving_foot_energy,
    potential_energy,
    push_off_reactions,
    push_off_slide_accel,
    push_off_solve,
    rest_reactions,
)
from biped_envs.models.integrator import rk8_step
from biped_envs.models.params import FOOT_TOE, CompassGaitParams
from biped_envs.models.systems import PUSH_OFF

PARAMS = CompassGaitParams()
P = PARAMS.as_array()


def standing(alpha, rear_torque=0.0):
    x = np.zeros(N_STATE)
    x[TH_ST], x[TH_SW] = -alpha, alpha
    u = np.zeros(N_INPUT)
    u[U_TRAILING_ANKLE] = rear_torque
    return x, u


def push_off_threshold(alpha):
    """Rear ankle torque that puts the rear centre of pressure exactly at the toe (the four-bar's onset)."""
    def toe_margin(torque):
        x, u = standing(alpha, torque)
        return -torque - P[FOOT_TOE] * rest_reactions(x, u, P)[3]

    # The statics are linear in the torque.
    m0, m1 = toe_margin(0.0), toe_margin(1.0)
    return -m0 / (m1 - m0)


@pytest.mark.parametrize("alpha", [0.1, 0.2, 0.3])
def test_symmetric_stance_reactions_match_the_static_balance(alpha):
    """Thesis ch. 5.1.4 with its missing tan α restored: R_y = m g + M g / 2, R_x = tan α (m g a / L + M g / 2)."""
    m, mh, g, a, L = PARAMS.leg_mass, PARAMS.hip_mass, PARAMS.gravity, PARAMS.leg_com, PARAMS.leg_length
    ffx, ffy, rfx, rfy = rest_reactions(*standing(alpha), P)
    assert ffy == pytest.approx(m * g + mh * g / 2, rel=1e-12)
    assert rfy == pytest.approx(m * g + mh * g / 2, rel=1e-12)
    assert rfx == pytest.approx(math.tan(alpha) * (m * g * a / L + mh * g / 2), rel=1e-12)
    assert ffx == pytest.approx(-rfx, rel=1e-12)


def test_standing_statics_solve_the_four_balance_equations_on_any_stance():
    """The closed-form rest reactions against a general solve of the four equations (rest_reactions' docstring),
    on random stances, torques, pushes and slopes: residuals at rounding level."""
    rng = np.random.default_rng(0)
    for _ in range(200):
        params = CompassGaitParams(slope=rng.uniform(-0.1, 0.1))
        p = params.as_array()
        m, L, b, g = params.leg_mass, params.leg_length, params.leg_length - params.leg_com, params.gravity
        x, u = np.zeros(N_STATE), rng.uniform(-20.0, 20.0, N_INPUT)
        x[TH_ST], x[TH_SW] = rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6)
        if abs(math.sin(x[TH_ST] - x[TH_SW])) < 0.05:  # the feet (nearly) at one point: no unique reactions
            continue
        th1, th2, gamma = x[TH_ST], x[TH_SW], params.slope
        mtot = params.hip_mass + 2.0 * m
        gx, gy = g * math.sin(gamma), -g * math.cos(gamma)
        a_mat = np.array([[0.0, 0.0, -L * math.cos(th2), L * math.sin(th2)],
                          [-L * math.cos(th1), L * math.sin(th1), 0.0, 0.0],
                          [1.0, 0.0, 1.0, 0.0],
                          [0.0, 1.0, 0.0, 1.0]])
        rhs = np.array([m * g * b * math.sin(th2 + gamma) - u[U_TRAILING_ANKLE] - u[U_HIP],
                        m * g * b * math.sin(th1 + gamma) - u[U_STANCE_ANKLE] + u[U_HIP],
                        -u[U_PUSH_X] - mtot * gx, -u[U_PUSH_Y] - mtot * gy])
        reactions = np.array(rest_reactions(x, u, p))
        assert np.allclose(reactions, np.linalg.solve(a_mat, rhs), rtol=1e-12, atol=1e-10)


def test_four_bar_at_its_onset_reproduces_the_statics():
    """At the threshold torque the four-bar at rest has zero acceleration and the same two ground reactions."""
    alpha = 0.2
    torque = push_off_threshold(alpha)
    x, u = standing(alpha, torque)
    x[TOE_X] = PARAMS.leg_length * (math.sin(-alpha) - math.sin(alpha)) + PARAMS.toe_length
    accelerations = push_off_solve(x, u, P)[:3]
    assert np.allclose(accelerations, 0.0, atol=1e-10)
    assert np.allclose(push_off_reactions(x, u, P), rest_reactions(x, u, P), atol=1e-9)


def loop_closure_error(x):
    L, lt = PARAMS.leg_length, PARAMS.toe_length
    ex = L * math.sin(x[TH_ST]) - L * math.sin(x[TH_SW]) - (x[TOE_X] - lt * math.cos(x[BETA]))
    ey = L * math.cos(x[TH_ST]) - L * math.cos(x[TH_SW]) - lt * math.sin(x[BETA])
    return math.hypot(ex, ey)


def start_push_off(alpha, torque):
    x, u = standing(alpha, torque)
    x[TOE_X] = PARAMS.leg_length * (math.sin(-alpha) - math.sin(alpha)) + PARAMS.toe_length
    return x, u


def test_loop_closure_drifts_less_than_a_micrometre_over_two_seconds():
    """A PD rear-ankle torque raises the heel to β = 0.1 rad and holds it while the walker sways for 2 s."""
    alpha = 0.2
    hold = push_off_threshold(alpha)
    x, u = start_push_off(alpha, hold)
    out = np.empty_like(x)
    worst, betas = 0.0, []
    for _ in range(200):
        u[U_TRAILING_ANKLE] = hold - 400.0 * (0.1 - x[BETA]) + 40.0 * x[DBETA]
        rk8_step(PUSH_OFF, x, u, P, 0.01, out)
        x[:] = out
        worst = max(worst, loop_closure_error(x))
        betas.append(x[BETA])
    assert max(betas) > 0.08  # it really moved
    assert worst <= 1e-6


def test_push_off_work_equals_the_change_of_mechanical_energy():
    """Constraint forces do no work: ΔT + ΔV equals the rear ankle's work (positive throughout a push-off)."""
    alpha = 0.2
    x, u = start_push_off(alpha, 1.2 * push_off_threshold(alpha))
    out = np.empty_like(x)

    def energy(state):
        return (kinetic_energy(state[TH_ST], state[TH_SW], state[3], state[4], P)
                + potential_energy(state[TH_ST], state[TH_SW], P))

    start = energy(x)
    for _ in range(30):
        rk8_step(PUSH_OFF, x, u, P, 0.01, out)
        x[:] = out
    assert x[WORK] > 1.0
    assert energy(x) - start == pytest.approx(x[WORK], rel=1e-7)


def walker_at_rest(alpha):
    s = wk.new_walker_state()
    s[TH_ST], s[TH_SW] = -alpha, alpha
    s[wk.MODE] = wk.REST
    return s


def test_rest_is_kept_under_zero_torque():
    s = walker_at_rest(0.2)
    wk.walker_step(s, np.zeros(N_INPUT), P, 0.01, 0.01)
    assert s[wk.MODE] == wk.REST


def test_push_off_beyond_the_threshold_raises_the_rear_heel():
    s = walker_at_rest(0.2)
    _, u = standing(0.2, 1.1 * push_off_threshold(0.2))
    wk.walker_step(s, u, P, 0.01, 0.01)
    assert s[wk.MODE] == wk.PUSH_OFF
    assert s[BETA] > 0.0


def test_push_off_just_below_the_threshold_keeps_the_heel_down():
    s = walker_at_rest(0.2)
    _, u = standing(0.2, 0.99 * push_off_threshold(0.2))
    wk.walker_step(s, u, P, 0.01, 0.01)
    assert s[wk.MODE] == wk.REST


def test_a_hip_torque_on_two_flat_feet_only_squeezes_the_legs():
    """Both feet pinned make a rigid triangle: a hip torque changes the horizontal reactions, not the loads."""
    x, u = standing(0.2)
    loads = rest_reactions(x, u, P)
    u[U_HIP] = -40.0
    squeezed = rest_reactions(x, u, P)
    assert squeezed[1] == pytest.approx(loads[1]) and squeezed[3] == pytest.approx(loads[3])
    assert squeezed[2] < loads[2] - 10.0


def test_dorsiflexing_the_rear_ankle_lifts_the_toe_and_the_rear_leg_swings():
    """A positive trailing-ankle torque pulls the toe up: its normal force is negative at once, so it lifts."""
    s = walker_at_rest(0.2)
    _, u = standing(0.2, 1.1 * push_off_threshold(0.2))
    for _ in range(20):
        wk.walker_step(s, u, P, 0.01, 0.01)
    assert s[wk.MODE] == wk.PUSH_OFF
    u[U_TRAILING_ANKLE] = 2.0
    assert push_off_reactions(s, u, P)[3] < 0.0
    wk.walker_step(s, u, P, 0.01, 0.01)
    assert s[wk.MODE] == wk.SINGLE


def test_hip_torque_early_in_push_off_slips_the_unloaded_front_foot():
    """The thesis' finding for its model B (ch. 6.2): bringing the rear leg forward slips the front foot, which
    the push-off has unloaded onto the rear toe."""
    s = walker_at_rest(0.2)
    _, u = standing(0.2, 1.1 * push_off_threshold(0.2))
    wk.walker_step(s, u, P, 0.01, 0.01)
    ffx, ffy, _, _ = push_off_reactions(s, u, P)
    assert ffy < 0.2 * PARAMS.total_mass * PARAMS.gravity
    u[U_HIP] = -40.0
    wk.walker_step(s, u, P, 0.01, 0.01)
    assert wk.FALL_REASONS[int(s[wk.FALL_REASON])] == "slip"


def test_walker_falling_back_lands_on_its_rear_foot_and_stops():
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, 3, 4]] = [-0.25, 0.25, 0.3, 0.5]  # too slow to vault the stance leg
    for _ in range(300):
        wk.walker_step(s, np.zeros(N_INPUT), P, 0.01, 0.01)
        if s[wk.MODE] != wk.SINGLE:
            break
    assert s[wk.MODE] == wk.REST
    assert s[TH_SW] == pytest.approx(-s[TH_ST], abs=1e-9)  # both feet on the ground


# --- The sliding front foot of the four-bar (foot_contact "slide_and_roll") ------------------------------------

SLIDING = CompassGaitParams(foot_contact="slide_and_roll")
SLIDING_P = SLIDING.as_array()


def test_a_front_foot_starting_to_slide_on_its_cone_edge_continues_the_sticking_four_bar():
    """Closed-form continuity at slip onset: with μd equal to the ratio |F_x| / F_y that the sticking four-bar needs,
    the sliding four-bar (friction μd opposing the slip) has the same accelerations, the same reactions and no slip
    acceleration (from rest, with the Baumgarte terms zero on the closed loop)."""
    alpha = 0.2
    x, u = start_push_off(alpha, 1.1 * push_off_threshold(alpha))
    u[U_HIP] = -3.0
    u[U_STANCE_ANKLE] = 1.5
    ffx, ffy, tx, ty = push_off_reactions(x, u, P)
    stuck = push_off_solve(x, u, P)
    p = CompassGaitParams(static_friction=abs(ffx / ffy), dynamic_friction=abs(ffx / ffy),
                          foot_contact="slide_and_roll").as_array()
    x[SLIDE_DIR] = -math.copysign(1.0, ffx)
    sliding = push_off_solve(x, u, p)
    np.testing.assert_allclose(sliding, stuck, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(push_off_reactions(x, u, p), (ffx, ffy, tx, ty), rtol=1e-10, atol=1e-10)
    assert push_off_slide_accel(x, p, *sliding[:3]) == pytest.approx(0.0, abs=1e-10)



def sliding_push_off(dt, trace=None):
    """The thesis' model-B slip (``test_hip_torque_early_in_push_off_slips_the_unloaded_front_foot``) with a front
    foot that slides: the heel rises in the first 0.01 s, a hip torque of −40 N·m swinging the rear leg forward
    for the next 0.03 s slides the front foot back, and friction then stops it (it sticks at t ≈ 0.08 s). Runs
    0.12 s; appends (state, inputs) after each control step to ``trace``."""
    s = walker_at_rest(0.2)
    _, u = standing(0.2, 1.1 * push_off_threshold(0.2))
    per_step = int(round(0.01 / dt))
    for k in range(12 * per_step):
        u[U_HIP] = -40.0 if per_step <= k < 4 * per_step else 0.0
        wk.walker_step(s, u, SLIDING_P, dt, 0.01)
        if trace is not None:
            trace.append((s.copy(), u.copy()))
    return s


def four_bar_energy(s):
    """Kinetic and potential energy with the front ankle at ``FOOT_X`` (the massless rear foot adds nothing)."""
    mtot = SLIDING.total_mass
    return (moving_foot_energy(s, SLIDING_P)
            - mtot * SLIDING.gravity * math.sin(SLIDING.slope) * s[wk.STANCE_X])


def test_the_four_bar_front_foot_slides_where_the_rigid_one_falls_and_its_energy_balances():
    """Where the rigid model falls ('slip'), the front foot slides and sticks again: energy + friction work − the
    torques' work (held over each control step) stays constant through slip onset and stick (no event gains
    energy)."""
    trace = []
    s = sliding_push_off(0.01, trace)
    assert all(state[wk.MODE] == wk.PUSH_OFF for state, _ in trace)
    slides = [bool(state[SLIDE_DIR]) for state, _ in trace]
    assert slides[0] is False and slides[1] and slides[-1] is False  # slip onset, then stick
    work, (prev, _) = 0.0, trace[0]
    e0 = four_bar_energy(prev) + prev[FRICTION_LOSS]
    for state, u in trace[1:]:
        work += (u[U_STANCE_ANKLE] * (state[TH_ST] - prev[TH_ST])
                 + u[U_HIP] * (state[TH_SW] - state[TH_ST] - prev[TH_SW] + prev[TH_ST])
                 + u[U_TRAILING_ANKLE] * (state[TH_SW] - state[BETA] - prev[TH_SW] + prev[BETA]))
        assert four_bar_energy(state) + state[FRICTION_LOSS] - work == pytest.approx(e0, abs=1e-6)
        prev = state
    assert s[FRICTION_LOSS] > 0.05 and wk.slip_distance(s) > 0.003


def test_four_bar_slip_and_stick_are_located_independently_of_the_control_step():
    coarse = sliding_push_off(0.01)
    fine = sliding_push_off(0.0025)
    assert wk.slip_distance(coarse) > 0.003 and coarse[SLIDE_DIR] == 0.0
    np.testing.assert_allclose(coarse[:wk.N_WALKER - 2], fine[:wk.N_WALKER - 2], atol=1e-9)


def test_the_rigid_four_bar_falls_where_the_sliding_one_slides():
    s = walker_at_rest(0.2)
    _, u = standing(0.2, 1.1 * push_off_threshold(0.2))
    wk.walker_step(s, u, SLIDING_P, 0.01, 0.01)
    rigid = s.copy()
    u[U_HIP] = -40.0
    wk.walker_step(rigid, u, P, 0.01, 0.01)
    wk.walker_step(s, u, SLIDING_P, 0.01, 0.01)
    assert wk.FALL_REASONS[int(rigid[wk.FALL_REASON])] == "slip"
    assert s[wk.MODE] == wk.PUSH_OFF and s[wk.SLIPPED] and s[SLIDE_DIR] == -1.0  # back, under the rear leg's pull


# --- The four-bar's front foot lifting: the walker stands on its rear toe (foot_contact "slide_and_roll") ---------


def world_masses(s, params):
    """(position, velocity) of the hip mass, then of the two leg masses sorted along the ground, in the world: the
    stance ankle where ``ankle_kinematics`` puts it from ``STANCE_X`` (in the four-bar the flat front foot's)."""
    L, a = params.leg_length, params.leg_com
    b = L - a
    if s[wk.MODE] == wk.PUSH_OFF:
        ax, ay, vx, vy = s[FOOT_X], 0.0, s[DFOOT_X], 0.0
    else:
        ax, ay, vx, vy = ankle_kinematics(s, params.as_array())
    th1, th2, w1, w2 = s[TH_ST], s[TH_SW], s[DTH_ST], s[DTH_SW]
    e1, de1 = np.array([math.sin(th1), math.cos(th1)]), np.array([math.cos(th1), -math.sin(th1)]) * w1
    e2, de2 = np.array([math.sin(th2), math.cos(th2)]), np.array([math.cos(th2), -math.sin(th2)]) * w2
    A, vA = np.array([ax + s[wk.STANCE_X], ay]), np.array([vx, vy])
    hip, v_hip = A + L * e1, vA + L * de1
    legs = sorted([(A + a * e1, vA + a * de1), (hip - b * e2, v_hip - b * de2)], key=lambda m: m[0][0])
    return np.concatenate([hip, v_hip] + [np.concatenate(m) for m in legs])


def lifting_four_bar():
    """A four-bar 0.05 s into a push-off from α = 0.2 (1.1 × the threshold torque), and a harder push (1.3 × the
    threshold, the thesis rule's saturated −30 N·m) under which its front foot's normal force is negative at once:
    the rear toe takes the whole weight and more (the foot lifts)."""
    s = walker_at_rest(0.2)
    _, u = standing(0.2, 1.1 * push_off_threshold(0.2))
    for _ in range(5):
        wk.walker_step(s, u, SLIDING_P, 0.01, 0.01)
    assert s[wk.MODE] == wk.PUSH_OFF and s[BETA] > 0.0
    u[U_TRAILING_ANKLE] = 1.3 * push_off_threshold(0.2)
    assert push_off_reactions(s, u, SLIDING_P)[1] < 0.0
    return s, u


def test_a_front_foot_lifting_in_the_four_bar_leaves_the_walker_on_its_rear_toe_with_every_velocity_kept():
    """A contact that opens is no impact: every point mass keeps its position and velocity, and the rear toe its
    place, as the four-bar becomes single support on the rear leg rolled on its toe (the rigid model falls)."""
    s, u = lifting_four_bar()
    rigid = s.copy()
    wk.walker_step(rigid, u, P, 0.01, 0.01)
    assert wk.FALL_REASONS[int(rigid[wk.FALL_REASON])] == "lift_off"
    before = s.copy()
    wk.walker_step(s, u, SLIDING_P, 1e-12, 0.01)  # the event at the step's start, then 1e-12 s on
    assert s[wk.MODE] == wk.MOVING and s[PIVOT] == PIVOT_TOE and s[wk.SWING_LEADS] == 1.0
    assert s[wk.STANCE_LEG] == 1.0 - before[wk.STANCE_LEG]
    assert s[BETA] == pytest.approx(before[BETA], abs=1e-9) and s[BETA] > 0.0
    np.testing.assert_allclose(world_masses(s, SLIDING), world_masses(before, SLIDING), atol=1e-9)
    assert s[wk.STANCE_X] + PARAMS.toe_length == pytest.approx(before[wk.STANCE_X] + before[TOE_X], abs=1e-12)
    assert moving_foot_energy(s, SLIDING_P) == pytest.approx(four_bar_energy(before), abs=1e-9)


def test_the_lifted_front_foot_landing_again_is_no_step():
    """With the rear ankle (now the stance ankle) pushing on, the lifted front foot comes down ahead of the rear one
    again within the next control step: an impact, but the feet keep their order, so the walker has taken no
    step; the rear foot leaves and the walker stands on the front foot."""
    s, u = lifting_four_bar()
    wk.walker_step(s, u, SLIDING_P, 1e-12, 0.01)
    assert s[wk.MODE] == wk.MOVING
    u[:] = 0.0
    u[U_STANCE_ANKLE] = -5.0
    for _ in range(100):
        wk.walker_step(s, u, SLIDING_P, 0.01, 0.01)
        if s[wk.SWING_LEADS] == 0.0:
            break
    assert s[wk.SWING_LEADS] == 0.0 and s[wk.MODE] == wk.SINGLE
    assert s[wk.STEPS] == 0.0 and s[wk.HEEL_STRUCK] == 0.0
    assert s[wk.STANCE_LEG] == 0.0  # the front leg carries the walker again

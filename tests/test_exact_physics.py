"""The phases' equations against Newton's laws and conservation of momentum computed here from the point masses, on
a walker whose leg length is not 1 and whose masses are not the defaults, so that a misplaced length or mass shows
(issue 20: docs/mutation.md lists the mutants these kill)."""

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
    N_INPUT,
    N_STATE,
    PIVOT,
    PIVOT_FLAT,
    PIVOT_TOE,
    SLIDE_DIR,
    TH_ST,
    TH_SW,
    U_HIP,
    U_STANCE_ANKLE,
    WORK,
    moving_foot_rates,
    moving_foot_solve,
    moving_heel_strike_rates,
    positive_power,
    single_support_accel,
    single_support_reaction,
)
from biped_envs.models.integrator import WS_MAT, WS_VEC, new_workspace
from biped_envs.models.params import CompassGaitParams

PARAMS = CompassGaitParams(hip_mass=7.0, leg_mass=3.0, leg_length=0.8, leg_com=0.3, slope=math.radians(2.0))
P = PARAMS.as_array()
# The walker's own scratch views, so that these calls use the kernels' compiled signatures (tests/test_sliding_feet.py).
_WORKSPACE = new_workspace()
SCRATCH = (_WORKSPACE[WS_MAT:WS_MAT + 5, :5], _WORKSPACE[WS_VEC, :5])


def _masses(th1, th2, params=PARAMS):
    """(mass, position relative to the stance ankle) of the hip and the two leg masses."""
    L, a = params.leg_length, params.leg_com
    hip = L * np.array([math.sin(th1), math.cos(th1)])
    return [(params.hip_mass, hip), (params.leg_mass, a * np.array([math.sin(th1), math.cos(th1)])),
            (params.leg_mass, hip - (L - a) * np.array([math.sin(th2), math.cos(th2)]))]


def _cross(r, v) -> float:
    return float(r[0] * v[1] - r[1] * v[0])


@pytest.mark.parametrize("gait, hip_torque", [((0.2, -0.3, 1.1, -0.4), 0.0), ((-0.15, 0.35, 0.7, 2.0), 4.0)])
def test_the_stance_reaction_is_the_rate_of_change_of_momentum_less_the_weight(gait, hip_torque):
    x = np.zeros(N_STATE)
    x[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = gait
    u = np.zeros(N_INPUT)
    u[U_HIP] = hip_torque
    dd1, dd2 = single_support_accel(x, u, P)
    th1, th2, w1, w2 = gait
    h = 1e-4  # Σ m r̈ by central differences of the positions along θ(t) = θ + θ̇ t + θ̈ t²/2

    def momentum_sum(t):
        q1, q2 = th1 + w1 * t + 0.5 * dd1 * t * t, th2 + w2 * t + 0.5 * dd2 * t * t
        return sum(m * r for m, r in _masses(q1, q2))

    mass_acceleration = (momentum_sum(h) - 2.0 * momentum_sum(0.0) + momentum_sum(-h)) / (h * h)
    total = PARAMS.hip_mass + 2.0 * PARAMS.leg_mass
    gravity = PARAMS.gravity * np.array([math.sin(PARAMS.slope), -math.cos(PARAMS.slope)])
    fx, fy = single_support_reaction(x, u, P)
    assert (fx, fy) == pytest.approx(mass_acceleration - total * gravity, abs=1e-5)


@pytest.mark.parametrize("ankle_velocity", [(0.0, 0.0), (0.15, 0.0), (-0.1, 0.05)])
def test_a_heel_strike_with_a_moving_ankle_conserves_both_momenta_with_the_ankles_velocity(ankle_velocity):
    """About the landing foot for the whole walker, and about the hip for the trailing leg: each point's velocity
    is its velocity relative to the stance ankle plus the ankle's; after the impact the landing foot is still."""
    th1, th2, dth1, dth2 = 0.25, -0.25, 1.3, 0.6
    va = np.array(ankle_velocity)
    hip, leg1, leg2 = (r for _, r in _masses(th1, th2))
    L, a, m, mh = PARAMS.leg_length, PARAMS.leg_com, PARAMS.leg_mass, PARAMS.hip_mass
    b = L - a
    v_hip = L * dth1 * np.array([math.cos(th1), -math.sin(th1)]) + va
    v_leg1 = a * dth1 * np.array([math.cos(th1), -math.sin(th1)]) + va
    v_leg2 = v_hip - b * dth2 * np.array([math.cos(th2), -math.sin(th2)])
    foot = hip - L * np.array([math.sin(th2), math.cos(th2)])
    about_foot = (mh * _cross(hip - foot, v_hip) + m * _cross(leg1 - foot, v_leg1)
                  + m * _cross(leg2 - foot, v_leg2))
    trailing = m * _cross(leg1 - hip, v_leg1)

    w1, w2 = moving_heel_strike_rates(th1, th2, dth1, dth2, va[0], va[1], P)
    # After: the landing foot is the origin, the new stance leg at θ2 (rate w1), the trailing leg at θ1 (rate w2).
    new_hip = L * np.array([math.sin(th2), math.cos(th2)])
    new_v_hip = L * w1 * np.array([math.cos(th2), -math.sin(th2)])
    new_leg = a * np.array([math.sin(th2), math.cos(th2)])
    new_v_leg = a * w1 * np.array([math.cos(th2), -math.sin(th2)])
    trail = new_hip - b * np.array([math.sin(th1), math.cos(th1)])
    v_trail = new_v_hip - b * w2 * np.array([math.cos(th1), -math.sin(th1)])
    after_foot = mh * _cross(new_hip, new_v_hip) + m * _cross(new_leg, new_v_leg) + m * _cross(trail, v_trail)
    after_trailing = m * _cross(trail - new_hip, v_trail)
    assert after_foot == pytest.approx(about_foot, abs=1e-10)
    assert after_trailing == pytest.approx(trailing, abs=1e-10)


@pytest.mark.parametrize("direction", [1.0, -1.0, 0.0])
def test_a_sliding_stance_foot_meets_coulombs_law_in_either_direction_and_a_sticking_one_stays(direction):
    """Sliding (σ = ±1): F_x = −μd σ F_y, friction against the slip; sticking (σ = 0): no foot acceleration."""
    params = CompassGaitParams(foot_contact="slide_and_roll", static_friction=0.5, dynamic_friction=0.4)
    x = np.zeros(N_STATE)
    x[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = (0.1, -0.2, 0.8, -0.3)
    x[SLIDE_DIR], x[DFOOT_X], x[PIVOT] = direction, 0.2 * direction, PIVOT_FLAT
    u = np.zeros(N_INPUT)
    u[U_HIP] = 5.0
    _, _, ddc, _, fx, fy = moving_foot_solve(x, u, params.as_array(), *SCRATCH)
    assert fy > 0.0
    if direction:
        assert fx == pytest.approx(-0.4 * direction * fy, rel=1e-12)
    else:
        assert ddc == 0.0


@pytest.mark.parametrize("u_hip, u_ankle", [(4.0, 3.0), (-4.0, 3.0), (4.0, -3.0), (-4.0, -3.0)])
def test_the_positive_work_rate_counts_each_actuator_only_while_it_does_work(u_hip, u_ankle):
    """Hip power τ_hip (θ̇_sw − θ̇_st), ankle power τ_ankle times the leg's rate relative to the foot (θ̇_st, or
    θ̇_st − β̇ on a rolling foot), each counted where positive."""
    dth1, dth2, dbeta = 0.9, -0.5, 0.3
    hip, ankle = max(0.0, u_hip * (dth2 - dth1)), max(0.0, u_ankle * dth1)
    assert positive_power(dth1, dth2, u_hip, u_ankle) == pytest.approx(hip + ankle, rel=1e-15)
    x = np.zeros(N_STATE)
    x[DTH_ST], x[DTH_SW], x[DBETA] = dth1, dth2, dbeta
    u = np.zeros(N_INPUT)
    u[U_HIP], u[U_STANCE_ANKLE] = u_hip, u_ankle
    dx = np.zeros(N_STATE)
    moving_foot_rates(x, u, P, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, dx)
    assert dx[WORK] == pytest.approx(hip + max(0.0, u_ankle * (dth1 - dbeta)), rel=1e-15)


def test_a_rolling_stance_foot_that_lands_flat_stops_turning():
    """On its toe and turning back (β = 0.01, β̇ = −2) under an ankle torque the toe holds, the swing foot 4 cm up,
    the foot lands flat within the step: plain single support again, the foot's pitch and pitch rate 0."""
    p = CompassGaitParams(slope=0.04, foot_contact="slide_and_roll").as_array()
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, BETA]] = 0.1, -0.3, 0.01
    s[[DTH_ST, DTH_SW, DBETA]] = 1.0, 0.3, -2.0
    s[wk.MODE], s[PIVOT] = wk.MOVING, PIVOT_TOE
    u = np.zeros(N_INPUT)
    u[U_STANCE_ANKLE] = -10.0
    wk.walker_step(s, u, p, 0.01, 0.01)
    assert s[wk.MODE] == wk.SINGLE and s[PIVOT] == PIVOT_FLAT
    assert s[BETA] == 0.0 and s[DBETA] == 0.0


def test_a_sliding_flat_foot_whose_centre_of_pressure_reaches_its_toe_rolls_onto_it_and_slides_on():
    """Sliding forward at 0.5 m/s on a flat foot (μ 0.3/0.25), an ankle torque of −40 N·m puts the centre of
    pressure past the toe within the step: the foot turns onto its toe (β > 0) and keeps sliding."""
    p = CompassGaitParams(foot_contact="slide_and_roll", static_friction=0.3, dynamic_friction=0.25).as_array()
    s = wk.new_walker_state()
    s[TH_ST] = s[TH_SW] = 0.05
    s[wk.MODE], s[SLIDE_DIR], s[DFOOT_X] = wk.MOVING, 1.0, 0.5
    u = np.zeros(N_INPUT)
    u[U_STANCE_ANKLE] = -40.0
    wk.walker_step(s, u, p, 0.01, 0.01)
    assert s[wk.MODE] == wk.MOVING and s[PIVOT] == PIVOT_TOE and s[BETA] > 0.0 and s[SLIDE_DIR] == 1.0

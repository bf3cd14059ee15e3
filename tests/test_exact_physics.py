"""The phases' equations against Newton's laws and conservation of momentum computed here from the point masses, on
a walker whose leg length is not 1 and whose masses are not the defaults, so that a misplaced length or mass shows
(issue 20: docs/mutation.md lists the mutants these kill)."""

import math

import numpy as np
import pytest

from biped_envs.models.compass_gait import (
    DTH_ST,
    DTH_SW,
    N_INPUT,
    N_STATE,
    TH_ST,
    TH_SW,
    U_HIP,
    moving_heel_strike_rates,
    single_support_accel,
    single_support_reaction,
)
from biped_envs.models.params import CompassGaitParams

PARAMS = CompassGaitParams(hip_mass=7.0, leg_mass=3.0, leg_length=0.8, leg_com=0.3, slope=math.radians(2.0))
P = PARAMS.as_array()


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

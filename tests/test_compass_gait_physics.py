"""Single support and heel strike of the analytic compass gait: conservation laws, a second derivation, convergence."""

import math

import numpy as np
import pytest

from biped_envs import analysis
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    DTH_ST,
    DTH_SW,
    N_INPUT,
    N_STATE,
    TH_ST,
    TH_SW,
    U_HIP,
    U_STANCE_ANKLE,
    _impact_momenta,
    heel_strike_rates,
    kinetic_energy,
    leg_dynamics,
    potential_energy,
    single_support_accel,
    single_support_reaction,
)
from biped_envs.models.integrator import integrate, rk8_step
from biped_envs.models.params import CompassGaitParams
from biped_envs.models.systems import HEEL_STRIKE, SINGLE_SUPPORT
from biped_envs.tasks import THESIS_PASSIVE_STATE

SLOPE_3DEG = math.radians(3.0)
PARAMS = CompassGaitParams(slope=SLOPE_3DEG)
P = PARAMS.as_array()
ZERO_INPUT = np.zeros(N_INPUT)


def state_vector(gait_state):
    x = np.zeros(N_STATE)
    x[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = gait_state
    return x


def point_masses(q, params=PARAMS):
    """(mass, position) of the hip and the two leg masses, straight from the geometry of the module docstring."""
    th1, th2 = q
    L, a = params.leg_length, params.leg_com
    b = L - a
    hip = L * np.array([math.sin(th1), math.cos(th1)])
    return [(params.hip_mass, hip), (params.leg_mass, a * np.array([math.sin(th1), math.cos(th1)])),
            (params.leg_mass, hip - b * np.array([math.sin(th2), math.cos(th2)]))]


def numerical_mass_matrix(q, params=PARAMS):
    """Σ m_i J_iᵀ J_i with the Jacobians J_i of the point positions taken by central differences."""
    eps = 1e-6
    matrix = np.zeros((2, 2))
    for index, (mass, _) in enumerate(point_masses(q, params)):
        jac = np.empty((2, 2))
        for k in range(2):
            e = np.zeros(2)
            e[k] = eps
            jac[:, k] = (point_masses(q + e, params)[index][1] - point_masses(q - e, params)[index][1]) / (2 * eps)
        matrix += mass * jac.T @ jac
    return matrix


def numerical_potential(q, params=PARAMS):
    gravity = params.gravity * np.array([math.sin(params.slope), -math.cos(params.slope)])
    return -sum(m * gravity @ r for m, r in point_masses(q, params))


def test_mass_matrix_matches_point_mass_kinetic_energy():
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-0.6, 0.6, 2)
        m11, m12, m22, _, _ = leg_dynamics(q[0], q[1], 0.0, 0.0, P)
        assert np.allclose([[m11, m12], [m12, m22]], numerical_mass_matrix(q), atol=1e-8)


def test_equations_of_motion_match_christoffel_form_of_the_geometry():
    """M q̈ + c + ∂V/∂q = 0 (passive), with c_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k and V, both built
    from the point-mass geometry alone by finite differences: an independent route to eq. 3.15."""
    rng = np.random.default_rng(1)
    eps = 1e-5
    for _ in range(10):
        q = rng.uniform(-0.5, 0.5, 2)
        dq = rng.uniform(-2, 2, 2)
        dm = np.empty((2, 2, 2))  # dm[:, :, k] = ∂M/∂q_k
        grad_v = np.empty(2)
        for k in range(2):
            e = np.zeros(2)
            e[k] = eps
            dm[:, :, k] = (numerical_mass_matrix(q + e) - numerical_mass_matrix(q - e)) / (2 * eps)
            grad_v[k] = (numerical_potential(q + e) - numerical_potential(q - e)) / (2 * eps)
        coriolis = np.array([sum((dm[i, j, k] - 0.5 * dm[j, k, i]) * dq[j] * dq[k]
                                 for j in range(2) for k in range(2)) for i in range(2)])
        ddq = np.linalg.solve(numerical_mass_matrix(q), -coriolis - grad_v)
        assert np.allclose(single_support_accel(state_vector([*q, *dq]), ZERO_INPUT, P), ddq, atol=1e-5)


def energy(x):
    return (kinetic_energy(x[TH_ST], x[TH_SW], x[DTH_ST], x[DTH_SW], P)
            + potential_energy(x[TH_ST], x[TH_SW], P))


def test_energy_is_conserved_over_a_passive_step():
    x = state_vector(THESIS_PASSIVE_STATE)
    out = np.empty_like(x)
    start = energy(x)
    trajectory_energy = []
    for _ in range(200):
        elapsed, event = integrate(SINGLE_SUPPORT, x, ZERO_INPUT, P, 0.01, 0.01, out)
        trajectory_energy.append(energy(out))
        x = out.copy()
        if event == HEEL_STRIKE:
            break
    assert event == HEEL_STRIKE
    drift = np.max(np.abs(np.array(trajectory_energy) - start)) / abs(start)
    assert drift <= 1e-9


def test_integrator_converges_at_eighth_order():
    x0 = state_vector(THESIS_PASSIVE_STATE)

    def final_state(h):
        x, out = x0.copy(), np.empty_like(x0)
        for _ in range(int(round(0.4 / h))):
            rk8_step(SINGLE_SUPPORT, x, ZERO_INPUT, P, h, out)
            x[:] = out
        return x

    reference = final_state(0.0025)
    errors = [np.max(np.abs(final_state(h) - reference)) for h in (0.08, 0.04)]
    order = math.log2(errors[0] / errors[1])
    assert order > 7.0


def random_pre_impact_states(n, seed=2):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        alpha = rng.uniform(0.1, 0.5)
        yield alpha, -alpha, rng.uniform(0.3, 2.5), rng.uniform(-2.5, 2.0)


def test_heel_strike_conserves_both_angular_momenta():
    for th1, th2, dth1, dth2 in random_pre_impact_states(50):
        w1, w2 = heel_strike_rates(th1, th2, dth1, dth2, P)
        _, about_landing_foot, trailing_about_hip, _ = _impact_momenta(th1, th2, dth1, dth2, P)
        after_foot, _, _, after_trailing = _impact_momenta(th2, th1, w1, w2, P)
        assert after_foot == pytest.approx(about_landing_foot, abs=1e-10)
        assert after_trailing == pytest.approx(trailing_about_hip, abs=1e-10)


def test_heel_strike_never_gains_kinetic_energy():
    for th1, th2, dth1, dth2 in random_pre_impact_states(200, seed=3):
        w1, w2 = heel_strike_rates(th1, th2, dth1, dth2, P)
        assert kinetic_energy(th2, th1, w1, w2, P) <= kinetic_energy(th1, th2, dth1, dth2, P) + 1e-12


def test_back_landing_is_the_mirrored_heel_strike_and_conserves_both_angular_momenta():
    """Rolling back, the foot behind lands: the same impact in the original frame, not a stop. Both momenta the
    heel strike conserves are conserved, no kinetic energy is gained, and the walker rolls on over the landing
    foot when the front foot lifts (the mirrored lift-off condition), else it stands."""
    rolled_on = 0
    for alpha, _, rate1, rate2 in random_pre_impact_states(100, seed=5):
        th1, th2, dth1, dth2 = -alpha, alpha, -rate1, -rate2  # the mirror image of a pre-impact state
        s = wk.new_walker_state()
        s[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = th1, th2, dth1, dth2
        wk._back_landing(s, P)
        if s[wk.MODE] == wk.REST:
            continue
        rolled_on += 1
        _, about_landing_foot, trailing_about_hip, _ = _impact_momenta(th1, th2, dth1, dth2, P)
        after_foot, _, _, after_trailing = _impact_momenta(s[TH_ST], s[TH_SW], s[DTH_ST], s[DTH_SW], P)
        assert (s[TH_ST], s[TH_SW]) == (th2, th1) and s[wk.STEPS] == 0
        assert after_foot == pytest.approx(about_landing_foot, abs=1e-10)
        assert after_trailing == pytest.approx(trailing_about_hip, abs=1e-10)
        assert kinetic_energy(th2, th1, s[DTH_ST], s[DTH_SW], P) <= kinetic_energy(th1, th2, dth1, dth2, P) + 1e-12
        assert s[DTH_ST] + s[DTH_SW] < 0.0  # the front foot rises: L sin α (w1 + w2) mirrored
    assert rolled_on > 50


def test_heel_strike_matches_goswami_closed_form():
    """Goswami, Thuilot and Espiau (1996) Q⁺ θ̇⁺ = Q⁻ θ̇⁻, rewritten in (stance, swing) order: a second derivation."""
    mh, m, L, a = PARAMS.hip_mass, PARAMS.leg_mass, PARAMS.leg_length, PARAMS.leg_com
    b = L - a
    for th1, th2, dth1, dth2 in random_pre_impact_states(20, seed=4):
        c = math.cos(th1 - th2)
        q_minus = np.array([[-m * a * b + (mh * L * L + 2 * m * a * L) * c, -m * a * b], [-m * a * b, 0.0]])
        q_plus = np.array([[m * L * (L - b * c) + m * a * a + mh * L * L, m * b * (b - L * c)],
                           [-m * b * L * c, m * b * b]])
        expected = np.linalg.solve(q_plus, q_minus @ np.array([dth1, dth2]))
        assert np.allclose(heel_strike_rates(th1, th2, dth1, dth2, P), expected, atol=1e-12)


def test_ground_reaction_standing_on_a_vertical_leg_is_the_weight():
    level = CompassGaitParams().as_array()
    fx, fy = single_support_reaction(state_vector([0.0, 0.0, 0.0, 0.0]), ZERO_INPUT, level)
    assert fx == pytest.approx(0.0, abs=1e-12)
    assert fy == pytest.approx(20.0 * 9.81, rel=1e-12)


def test_hip_torque_accelerates_the_swing_leg_in_the_positive_sense():
    u = ZERO_INPUT.copy()
    u[U_HIP] = 10.0
    level = CompassGaitParams().as_array()
    x = state_vector([0.0, 0.0, 0.0, 0.0])
    _, dd_sw = single_support_accel(x, u, level)
    assert dd_sw > 0.0
    u[:] = 0.0
    u[U_STANCE_ANKLE] = 10.0
    dd_st, _ = single_support_accel(x, u, level)
    assert dd_st > 0.0


def heel_strike_states(dt, n_steps=3):
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = THESIS_PASSIVE_STATE
    states = []
    for _ in range(int(round(3.0 / dt))):
        wk.walker_step(s, ZERO_INPUT, P, dt, 0.01)
        if s[wk.HEEL_STRUCK]:
            states.append(s[wk.POST_IMPACT:wk.POST_IMPACT + 4].copy())
            if len(states) == n_steps:
                return np.array(states)
    raise AssertionError("too few heel strikes")


def test_heel_strike_states_do_not_depend_on_the_control_step():
    reference = heel_strike_states(0.01)
    for dt in (0.001, 0.02):
        assert np.max(np.abs(heel_strike_states(dt) - reference)) <= 1e-8


@pytest.fixture(scope="module")
def passive_fixed_point():
    stepper = analysis.compass_gait_stepper(PARAMS)
    start = analysis.state_to_section(np.array(THESIS_PASSIVE_STATE))
    return analysis.find_fixed_point(stepper, start)


def test_passive_walker_has_a_stable_period_one_limit_cycle(passive_fixed_point):
    assert passive_fixed_point.residual <= 1e-10
    assert passive_fixed_point.stable
    # Goswami et al. (1996) report (θ_ns, θ_s, θ̇_ns, θ̇_s) = (0.2187, −0.3234, −0.3772, −1.0918) from the vertical,
    # i.e. ±0.2711 from the 3° slope's normal with rates 1.0918 and 0.3772 in this convention.
    assert passive_fixed_point.point == pytest.approx([-0.2711, 1.0918, 0.3772], abs=2e-3)


def test_thesis_initial_condition_converges_to_the_limit_cycle(passive_fixed_point):
    stepper = analysis.compass_gait_stepper(PARAMS)
    z = analysis.state_to_section(np.array(THESIS_PASSIVE_STATE))
    for _ in range(40):
        z = stepper(z)
    assert np.max(np.abs(z - passive_fixed_point.point)) < 1e-6


def test_impact_loss_equals_potential_gain_on_the_limit_cycle(passive_fixed_point):
    z = passive_fixed_point.point
    step_length = 2 * PARAMS.leg_length * math.sin(-z[0])
    gained = PARAMS.total_mass * PARAMS.gravity * step_length * math.sin(SLOPE_3DEG)
    assert analysis.energy_lost_per_step(z, PARAMS) == pytest.approx(gained, rel=1e-8)

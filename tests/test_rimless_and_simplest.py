"""The rimless wheel and Garcia's simplest walker against their closed forms and published numbers."""

import math

import numpy as np
import pytest

from biped_envs import analysis
from biped_envs.models.compass_gait import DTH_ST, N_INPUT, N_STATE, TH_ST
from biped_envs.models.integrator import integrate
from biped_envs.models.params import RimlessWheelParams, SimplestWalkerParams
from biped_envs.models.rimless_wheel import (
    minimum_post_impact_rate,
    rimless_wheel_impact_ratio,
    step_map_closed_form,
    steady_rolling_rate,
)
from biped_envs.models.systems import RIMLESS_WHEEL


@pytest.mark.parametrize("spokes", [5, 6, 8, 12])
def test_rimless_wheel_impact_keeps_cos_2pi_over_n_of_the_rate(spokes):
    params = RimlessWheelParams(spokes=spokes, slope=0.1)
    assert rimless_wheel_impact_ratio(params.as_array()) == pytest.approx(math.cos(2 * math.pi / spokes), abs=1e-15)
    stepper = analysis.rimless_wheel_stepper(params)
    x = np.zeros(N_STATE)
    x[TH_ST], x[DTH_ST] = -params.half_spoke_angle, 2.0
    out = np.empty_like(x)
    integrate(RIMLESS_WHEEL, x, np.zeros(N_INPUT), params.as_array(), 20.0, 0.01, out)
    assert stepper(np.array([2.0]))[0] == pytest.approx(math.cos(2 * math.pi / spokes) * out[DTH_ST], rel=1e-12)


@pytest.mark.parametrize("spokes, slope", [(6, 0.3), (8, 0.08), (12, 0.04)])
def test_rimless_wheel_rolls_to_its_closed_form_steady_speed(spokes, slope):
    params = RimlessWheelParams(spokes=spokes, slope=slope)
    post, _ = steady_rolling_rate(params)
    assert post > minimum_post_impact_rate(params)  # the steady gait exists
    stepper = analysis.rimless_wheel_stepper(params)
    z = np.array([post * 1.5])
    for _ in range(150):  # the map contracts by cos²(2π/n) per step
        z = stepper(z)
    assert z[0] == pytest.approx(post, rel=1e-9)
    assert step_map_closed_form(post, params) == pytest.approx(post, rel=1e-12)


def test_rimless_wheel_without_enough_speed_rocks_back():
    params = RimlessWheelParams(spokes=8, slope=0.02)
    slow = 0.9 * minimum_post_impact_rate(params)
    assert np.isnan(analysis.rimless_wheel_stepper(params)(np.array([slow]))[0])
    assert math.isnan(step_map_closed_form(slow, params))


def test_simplest_walker_matches_garcias_published_gait():
    """Garcia et al. (1998), γ = 0.009: θ* = 0.200310900544287, θ̇* = −0.199832473004977, φ̇* = −0.015822999948318
    (their sign convention; here θ_st = −θ, θ̇_sw = φ̇ − θ̇); the gait is stable with a complex pair of real part
    about −0.19 and one eigenvalue at zero."""
    fixed = analysis.find_fixed_point(analysis.simplest_walker_stepper(SimplestWalkerParams(slope=0.009)),
                                      np.array([-0.2, 0.2, 0.18]))
    theta, dtheta, dphi = 0.200310900544287, -0.199832473004977, -0.015822999948318
    assert fixed.point == pytest.approx([-theta, -dtheta, dphi - dtheta], abs=1e-9)
    assert fixed.residual <= 1e-10
    assert fixed.stable
    moduli = np.sort(np.abs(fixed.eigenvalues))
    assert moduli[0] < 1e-6
    assert np.max(fixed.eigenvalues.real[np.abs(fixed.eigenvalues.imag) > 0]) == pytest.approx(-0.19, abs=0.005)


@pytest.mark.parametrize("slope", [0.004, 0.009, 0.013])
def test_simplest_walker_has_a_stable_period_one_gait_at_small_slopes(slope):
    # Garcia's scaling: θ* ≈ 0.943 γ^(1/3) for the long-period gait.
    guess = 0.943 * slope ** (1 / 3)
    fixed = analysis.find_fixed_point(analysis.simplest_walker_stepper(SimplestWalkerParams(slope=slope)),
                                      np.array([-guess, guess, 0.9 * guess]))
    assert fixed.residual <= 1e-10
    assert fixed.stable
    assert -fixed.point[0] == pytest.approx(guess, rel=0.05)


def test_bad_wheel_parameters_are_rejected():
    with pytest.raises(ValueError, match="spokes"):
        RimlessWheelParams(spokes=2)
    with pytest.raises(ValueError, match="leg_length"):
        RimlessWheelParams(leg_length=-1.0)

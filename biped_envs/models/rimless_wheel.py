"""The rimless wheel (thesis ch. 3.2; McGeer 1990, Coleman et al. 1997), in this project's angle convention.

The stance spoke's angle θ is measured from the ground normal, positive when the hub is ahead of its foot, so a step
runs from θ = −π/n to θ = +π/n. Between impacts the wheel is an inverted pendulum, θ̈ = (g/L) sin(θ + γ); at each
impact the next spoke lands and the plastic collision keeps the angular momentum about its foot, so
θ̇⁺ = cos(2π/n) θ̇⁻ (thesis eq. 3.6; spokes massless).

Energy balance over a step gives the closed forms used by the tests. The hub falls 2 L sin(π/n) sin γ per step, so
    θ̇⁻² = θ̇⁺² + 4 (g/L) sin(π/n) sin γ
(the thesis' eq. 3.2 writes sin α with α the inter-spoke angle where the slope's sin γ belongs), and the steady
rolling speed is θ̇⁻* = sqrt(4 (g/L) sin(π/n) sin γ) / sin(2π/n), θ̇⁺* = cos(2π/n) θ̇⁻*. A step completes only if
the wheel has the energy to vault over the apex θ = −γ: θ̇⁺ > sqrt(2 (g/L) (1 − cos(π/n − γ))). (The thesis' eq.
3.9 does not follow from this balance and is not used.)
"""

from __future__ import annotations

import math

from numba import njit

from biped_envs.models.compass_gait import DTH_ST, TH_ST
from biped_envs.models.params import RW_GRAVITY, RW_LEG_LENGTH, RW_SLOPE, RW_SPOKES, RimlessWheelParams


@njit(cache=True)
def rimless_wheel_rhs(x, p, dx):
    dx[:] = 0.0
    dx[TH_ST] = x[DTH_ST]
    dx[DTH_ST] = p[RW_GRAVITY] / p[RW_LEG_LENGTH] * math.sin(x[TH_ST] + p[RW_SLOPE])


@njit(cache=True)
def rimless_wheel_impact_ratio(p):
    return math.cos(2.0 * math.pi / p[RW_SPOKES])


def steady_rolling_rate(params: RimlessWheelParams) -> tuple[float, float]:
    """Closed-form (post-impact, pre-impact) spoke rates of the steady rolling gait."""
    half = params.half_spoke_angle
    pre = math.sqrt(4 * params.gravity / params.leg_length * math.sin(half) * math.sin(params.slope))
    pre /= math.sin(2 * half)
    return math.cos(2 * half) * pre, pre


def minimum_post_impact_rate(params: RimlessWheelParams) -> float:
    """The smallest post-impact rate that carries the hub over the apex θ = −γ."""
    half = params.half_spoke_angle
    if params.slope >= half:  # the wheel starts each step already past the apex
        return 0.0
    return math.sqrt(2 * params.gravity / params.leg_length * (1 - math.cos(half - params.slope)))


def step_map_closed_form(post_impact_rate: float, params: RimlessWheelParams) -> float:
    """The next post-impact rate from this one, by the energy balance (NaN if the wheel cannot vault the apex)."""
    if post_impact_rate <= minimum_post_impact_rate(params):
        return math.nan
    half = params.half_spoke_angle
    gain = 4 * params.gravity / params.leg_length * math.sin(half) * math.sin(params.slope)
    return math.cos(2 * half) * math.sqrt(post_impact_rate**2 + gain)

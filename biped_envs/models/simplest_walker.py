"""Garcia et al.'s simplest walking model (1998), in this project's angle convention.

It is the compass gait of ``compass_gait.py`` in the limit m/mH → 0 with the leg mass at the foot (a = 0, b = L),
scaled so that L = g = 1. Taking that limit of the compass-gait equations gives

    θ̈1 = sin(θ1 + γ)
    θ̈2 = cos(θ1 − θ2) θ̈1 − sin(θ1 − θ2) θ̇1² − sin(θ2 + γ)

which is Garcia's pair (θ̈ = sin(θ − γ), φ̈ = θ̈ + θ̇² sin φ − cos(θ − γ) sin φ) after the change of variables
θ1 = −θ, θ2 = φ − θ (Garcia measures θ the other way and φ between the legs). The heel strike keeps the hip's
angular momentum about the landing foot and the swing foot's about the hip, which in the limit reads
θ̇1⁺ = cos(2α) θ̇1⁻ and θ̇2⁺ = cos²(2α) θ̇1⁻ with 2α the inter-leg angle (Garcia's eq. 5 in these variables).
"""

from __future__ import annotations

import math

from numba import njit

from biped_envs.models.compass_gait import DTH_ST, DTH_SW, TH_ST, TH_SW


@njit(cache=True)
def simplest_walker_rhs(x, p, dx):
    th1, th2, dth1 = x[TH_ST], x[TH_SW], x[DTH_ST]
    gamma = p[0]
    dd1 = math.sin(th1 + gamma)
    dx[:] = 0.0
    dx[TH_ST] = x[DTH_ST]
    dx[TH_SW] = x[DTH_SW]
    dx[DTH_ST] = dd1
    dx[DTH_SW] = math.cos(th1 - th2) * dd1 - math.sin(th1 - th2) * dth1 * dth1 - math.sin(th2 + gamma)


@njit(cache=True)
def simplest_walker_heel_strike(th1, th2, dth1):
    """Post-impact (θ_st, θ_sw, θ̇_st, θ̇_sw) from the pre-impact stance angle and rate (legs swap)."""
    c = math.cos(th1 - th2)
    return th2, th1, c * dth1, c * c * dth1

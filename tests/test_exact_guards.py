"""The single-support guards, the linear solve every phase uses, and the parameters' contract, against values
computed here (issue 20: docs/mutation.md lists the mutants these kill)."""

import dataclasses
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
    U_STANCE_ANKLE,
    single_support_reaction,
)
from biped_envs.models.integrator import WS_MAT, WS_VEC, new_workspace
from biped_envs.models.linalg import solve_in_place
from biped_envs.models.params import CompassGaitParams, RimlessWheelParams
from biped_envs.models.rimless_wheel import rimless_wheel_rhs
from biped_envs.models.systems import (
    LIFT_OFF,
    MAX_GUARDS,
    SINGLE_SUPPORT,
    SLIP,
    ZMP_HEEL,
    ZMP_TOE,
    guards_in,
)

_WORKSPACE = new_workspace()  # the walker's own scratch views (tests/test_sliding_feet.py)


@pytest.mark.parametrize("ankle_torque", [6.0, -6.0, 0.0])
def test_the_single_support_contact_guards_are_load_friction_margin_and_the_centre_of_pressure_margins(
        ankle_torque):
    """Lift-off F_y; slip μ F_y − |F_x|; the centre of pressure −τ/F_y inside [−heel, toe]: toe F_y + τ and
    heel F_y − τ (each ≥ 0 while the contact holds)."""
    params = CompassGaitParams(foot_length=0.3, ankle_from_heel=0.08, friction=0.6)
    p = params.as_array()
    x = np.zeros(N_STATE)
    x[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = (0.15, -0.2, 1.4, -0.6)
    u = np.zeros(N_INPUT)
    u[U_HIP], u[U_STANCE_ANKLE] = 3.0, ankle_torque
    fx, fy = single_support_reaction(x, u, p)
    assert fy > 100.0 and fx != 0.0
    g = np.zeros(MAX_GUARDS)
    guards_in(SINGLE_SUPPORT, x, u, p, g, _WORKSPACE[WS_MAT:WS_MAT + 5, :5], _WORKSPACE[WS_VEC, :5])
    assert g[LIFT_OFF] == pytest.approx(fy, rel=1e-12)
    assert g[SLIP] == pytest.approx(0.6 * fy - abs(fx), rel=1e-12)
    assert g[ZMP_TOE] == pytest.approx(0.22 * fy + ankle_torque, rel=1e-12)
    assert g[ZMP_HEEL] == pytest.approx(0.08 * fy - ankle_torque, rel=1e-12)


def test_the_linear_solve_eliminates_a_factor_of_minus_one():
    """x + 2y = 3, −x + y = 0: x = y = 1 (the elimination factor of the second row is exactly −1)."""
    A = _WORKSPACE[WS_MAT:WS_MAT + 2, :2]
    r = _WORKSPACE[WS_VEC, :2]
    A[:] = [[1.0, 2.0], [-1.0, 1.0]]
    r[:] = [3.0, 0.0]
    assert np.allclose(solve_in_place(A, r), [1.0, 1.0], rtol=0.0, atol=1e-15)


def test_the_rimless_wheel_falls_about_its_spoke_as_an_inverted_pendulum_of_its_length():
    """θ̈ = (g / L) sin(θ + γ)."""
    params = RimlessWheelParams(leg_length=0.5, gravity=9.81, slope=0.08)
    x, dx = np.zeros(N_STATE), np.zeros(N_STATE)
    x[TH_ST], x[DTH_ST] = 0.1, 0.7
    rimless_wheel_rhs(x, params.as_array(), dx)
    assert dx[TH_ST] == 0.7
    assert dx[DTH_ST] == pytest.approx(9.81 / 0.5 * math.sin(0.18), rel=1e-12)


@pytest.mark.parametrize("make", [CompassGaitParams, RimlessWheelParams])
def test_the_parameters_are_frozen_so_their_kernel_array_cannot_go_stale(make):
    params = make()
    with pytest.raises(dataclasses.FrozenInstanceError):
        params.leg_length = 2.0


def test_the_leg_length_may_reach_100_m_and_no_further():
    assert CompassGaitParams(leg_length=100.0, leg_com=50.0).leg_length == 100.0
    with pytest.raises(ValueError, match="leg_length"):
        CompassGaitParams(leg_length=100.5, leg_com=50.0)

"""The rolling stance foot of ``foot_contact="slide_and_roll"``: rotation about the toe or heel, flat landing."""

import math

import numpy as np
import pytest

from biped_envs import analysis
from biped_envs.envs.compass_gait import CompassGaitEnv
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DTH_ST,
    DTH_SW,
    N_INPUT,
    PIVOT,
    PIVOT_FLAT,
    PIVOT_HEEL,
    PIVOT_TOE,
    TH_ST,
    TH_SW,
    U_HIP,
    U_STANCE_ANKLE,
    WORK,
    ankle_kinematics,
    contact_impact_rates,
    kinetic_energy,
    moving_foot_energy,
    moving_foot_solve,
)
from biped_envs.models.integrator import WS_MAT, WS_VEC, new_workspace
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import THESIS_PASSIVE_STATE

PARAMS = CompassGaitParams(slope=0.04, foot_contact="slide_and_roll")
P = PARAMS.as_array()
# The walker's own scratch views (a 2-D block of its workspace, one row of it), so that these direct calls use the
# kernels' compiled signatures rather than compiling new ones beside them.
_WORKSPACE = new_workspace()
SCRATCH = (_WORKSPACE[WS_MAT:WS_MAT + 5, :5], _WORKSPACE[WS_VEC, :5])


def rolled_walker(th1, th2, beta, rates, pivot=PIVOT_TOE):
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, BETA]] = th1, th2, beta
    s[[DTH_ST, DTH_SW, DBETA]] = rates
    s[wk.MODE] = wk.MOVING
    s[PIVOT] = pivot
    return s


def point_masses(s, params=PARAMS):
    """(mass, position, velocity) of the three point masses, relative to where the ankle stood flat."""
    ax, ay, vx, vy = ankle_kinematics(s, params.as_array())
    L, a = params.leg_length, params.leg_com
    b = L - a
    th1, th2, w1, w2 = s[TH_ST], s[TH_SW], s[DTH_ST], s[DTH_SW]
    e1, de1 = np.array([math.sin(th1), math.cos(th1)]), np.array([math.cos(th1), -math.sin(th1)]) * w1
    e2, de2 = np.array([math.sin(th2), math.cos(th2)]), np.array([math.cos(th2), -math.sin(th2)]) * w2
    A, vA = np.array([ax, ay]), np.array([vx, vy])
    hip, v_hip = A + L * e1, vA + L * de1
    return [(params.hip_mass, hip, v_hip), (params.leg_mass, A + a * e1, vA + a * de1),
            (params.leg_mass, hip - b * e2, v_hip - b * de2)]


def cross(r, v):
    return r[0] * v[1] - r[1] * v[0]


@pytest.mark.parametrize("pivot, beta, omega", [(PIVOT_TOE, 0.1, 0.0), (PIVOT_TOE, 0.3, 0.7),
                                                (PIVOT_HEEL, -0.2, -0.5)])
def test_a_walker_held_rigid_on_its_toe_is_an_inverted_pendulum(pivot, beta, omega):
    """The torques that keep the legs fixed to the foot (θ̈1 = θ̈2 = β̈) turn the walker into one rigid body rotating
    about the pivot: I β̈ = the moment of gravity about the pivot, and the reaction is Σ m a − m g."""
    th1, th2 = 0.15, -0.1
    s = rolled_walker(th1, th2, beta, (omega, omega, omega), pivot)

    def accel(u_hip, u_ankle):
        u = np.zeros(N_INPUT)
        u[U_HIP], u[U_STANCE_ANKLE] = u_hip, u_ankle
        return np.array(moving_foot_solve(s, u, P, *SCRATCH))

    base, d_hip, d_ankle = accel(0.0, 0.0), accel(1.0, 0.0) - accel(0.0, 0.0), accel(0.0, 1.0) - accel(0.0, 0.0)
    # Relative accelerations θ̈1 − β̈ and θ̈2 − β̈ are affine in the torques: zero them.
    rel = lambda v: np.array([v[0] - v[3], v[1] - v[3]])  # noqa: E731
    torques = np.linalg.solve(np.column_stack([rel(d_hip), rel(d_ankle)]), -rel(base))
    dd1, dd2, ddc, ddb, fx, fy = accel(*torques)
    assert dd1 == pytest.approx(ddb, abs=1e-10) and dd2 == pytest.approx(ddb, abs=1e-10) and ddc == 0.0

    d0 = PARAMS.toe_length if pivot == PIVOT_TOE else -PARAMS.ankle_from_heel
    pivot_point = np.array([d0, 0.0])  # where the pivot stands, relative to the flat ankle
    g = PARAMS.gravity * np.array([math.sin(PARAMS.slope), -math.cos(PARAMS.slope)])
    inertia = moment = 0.0
    force = -PARAMS.total_mass * g
    for mass, r, _ in point_masses(s):
        rel_r = r - pivot_point
        inertia += mass * rel_r @ rel_r
        moment -= cross(rel_r, mass * g)  # clockwise, the sense of β
    alpha = moment / inertia
    assert ddb == pytest.approx(alpha, rel=1e-10)
    for mass, r, _ in point_masses(s):  # a rigid body turning clockwise: a = α (r_y, −r_x) − ω² r
        rel_r = r - pivot_point
        force = force + mass * (alpha * np.array([rel_r[1], -rel_r[0]]) - omega * omega * rel_r)
    assert (fx, fy) == pytest.approx(tuple(force), rel=1e-10, abs=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_a_flat_landing_stops_the_ankle_keeps_the_momenta_the_impulse_cannot_change_and_loses_energy(seed):
    """The impulse acts at the ankle: the walker's angular momentum about the ankle and the swing leg's about the
    hip are conserved, and the kinetic energy drops."""
    rng = np.random.default_rng(seed)
    s = rolled_walker(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), 0.0, rng.uniform(-2.0, 2.0, 3),
                      PIVOT_TOE if seed % 2 else PIVOT_HEEL)
    w1, w2, w3 = contact_impact_rates(s, P, PIVOT_FLAT, 0.0, *SCRATCH)
    after = s.copy()
    after[[DTH_ST, DTH_SW, DBETA]] = w1, w2, w3
    after[PIVOT] = PIVOT_FLAT
    assert w3 == 0.0 and ankle_kinematics(after, P)[2:] == (0.0, 0.0)
    before_masses, after_masses = point_masses(s), point_masses(after)
    ankle = np.array(ankle_kinematics(s, P)[:2])
    about_ankle = [sum(cross(r - ankle, mass * v) for mass, r, v in masses) for masses in (before_masses,
                                                                                          after_masses)]
    assert about_ankle[1] == pytest.approx(about_ankle[0], rel=1e-12, abs=1e-12)
    hip = before_masses[0][1]
    swing = [cross(masses[2][1] - hip, masses[2][0] * masses[2][2]) for masses in (before_masses, after_masses)]
    assert swing[1] == pytest.approx(swing[0], rel=1e-12, abs=1e-12)
    assert kinetic_energy(s[TH_ST], s[TH_SW], w1, w2, P) < moving_foot_energy(s, P) - moving_foot_energy(
        rolled_walker(s[TH_ST], s[TH_SW], 0.0, (0.0, 0.0, 0.0)), P)


def test_the_other_edge_touching_down_keeps_the_ankle_in_place_and_loses_energy():
    """On its toe with an ankle torque that pushes the heel down the toe unloads: the foot turns onto its heel."""
    s = rolled_walker(0.2, -0.15, 0.12, (0.8, 0.4, 0.9))
    u = np.zeros(N_INPUT)
    u[U_STANCE_ANKLE] = 5.0  # the toe's normal force −τ / l_t < 0
    assert moving_foot_solve(s, u, P, *SCRATCH)[5] < 0.0
    ankle = np.array(ankle_kinematics(s, P)[:2]) + [s[wk.STANCE_X], 0.0]
    energy = analysis.walker_energy(s, P)
    wk.walker_step(s, u, P, 1e-9, 0.01)
    assert s[wk.MODE] == wk.MOVING and s[PIVOT] == PIVOT_HEEL and s[BETA] < 0.0
    assert np.array(ankle_kinematics(s, P)[:2]) + [s[wk.STANCE_X], 0.0] == pytest.approx(ankle, abs=1e-8)
    assert analysis.walker_energy(s, P) < energy


def rolling_run(dt, duration=0.14, torque=-40.0):
    """The passive gait's start with a stance ankle torque past what the toe can hold: the foot rolls onto it (to
    β ≈ 0.3 in 0.14 s; held on, the torque would tip the foot up to vertical, where the walker falls)."""
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = THESIS_PASSIVE_STATE
    u = np.zeros(N_INPUT)
    u[U_STANCE_ANKLE] = torque
    trace = [s.copy()]
    for _ in range(int(round(duration / dt))):
        wk.walker_step(s, u, P, dt, 0.01)
        trace.append(s.copy())
    return trace


def test_a_constant_ankle_torque_rolls_the_foot_with_the_energy_it_gives_counted():
    """With only the ankle torque τ acting (no slip: high friction) the energy changes by τ Δ(θ_st − β)."""
    trace = rolling_run(0.01)
    rolled = [s for s in trace if s[wk.MODE] == wk.MOVING]
    assert len(rolled) == len(trace) - 1 and rolled[-1][BETA] > 0.25 and all(s[PIVOT] == PIVOT_TOE for s in rolled)
    first = rolled[0]
    e0 = analysis.walker_energy(first, P) + 40.0 * (first[TH_ST] - first[BETA])
    for s in rolled:
        assert analysis.walker_energy(s, P) + 40.0 * (s[TH_ST] - s[BETA]) == pytest.approx(e0, abs=1e-8)


def test_rolling_events_are_located_independently_of_the_control_step():
    """The same state after the roll's onset whatever the control step (the positive work, whose integrand has a
    kink where the ankle's power changes sign, only to the integrator's accuracy there)."""
    a, b = rolling_run(0.01)[-1], rolling_run(0.005)[-1]
    exact = np.arange(wk.N_WALKER - 2) != WORK
    np.testing.assert_allclose(a[:wk.N_WALKER - 2][exact], b[:wk.N_WALKER - 2][exact], atol=1e-9)
    assert a[WORK] == pytest.approx(b[WORK], rel=1e-4)


def test_the_rigid_walker_falls_where_the_rolling_one_rolls():
    kwargs = dict(task="Passive", init_state=THESIS_PASSIVE_STATE, max_ankle_torque=40.0)
    action = np.array([0.0, -1.0, 0.0])
    rigid = CompassGaitEnv(**kwargs)
    rigid.reset(seed=0)
    assert rigid.step(action)[4]["fall_reason"] == "zmp"
    rolling = CompassGaitEnv(foot_contact="slide_and_roll", **kwargs)
    rolling.reset(seed=0)
    _, _, terminated, _, info = rolling.step(action)
    assert not terminated and info["stance_foot_pitch"] > 0.0 and not info["zmp_in_support"]
    assert info["zmp"] == pytest.approx(PARAMS.toe_length * math.cos(info["stance_foot_pitch"]))

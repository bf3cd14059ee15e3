"""The sliding stance foot of ``foot_contact="slide_and_roll"``: Coulomb stick-slip as events of the hybrid walker."""

import math

import numpy as np
import pytest

from biped_envs import analysis
from biped_envs.envs.compass_gait import CompassGaitEnv
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    DFOOT_X,
    DTH_ST,
    DTH_SW,
    FRICTION_LOSS,
    N_INPUT,
    SLIDE_DIR,
    TH_ST,
    TH_SW,
    U_HIP,
    U_STANCE_ANKLE,
    moving_foot_solve,
)
from biped_envs.models.integrator import WS_MAT, WS_VEC, new_workspace
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import THESIS_PASSIVE_STATE

# The walker's own scratch views (a 2-D block of its workspace, one row of it), so that these direct calls use the
# kernels' compiled signatures rather than compiling new ones beside them.
_WORKSPACE = new_workspace()
SCRATCH = (_WORKSPACE[WS_MAT:WS_MAT + 5, :5], _WORKSPACE[WS_VEC, :5])


def sliding_walker(params, theta, v0):
    """A walker on one flat stance foot sliding forward at ``v0`` with both legs at ``theta``, at rest otherwise."""
    s = wk.new_walker_state()
    s[TH_ST] = s[TH_SW] = theta
    s[wk.MODE] = wk.MOVING
    s[SLIDE_DIR] = 1.0
    s[DFOOT_X] = v0
    return s


def test_friction_arguments_are_validated_and_friction_sets_both():
    p = CompassGaitParams(friction=0.5)
    assert p.static_friction == p.dynamic_friction == p.friction == 0.5
    p = CompassGaitParams()
    assert (p.static_friction, p.dynamic_friction, p.friction) == (0.8, 0.76, 0.8)
    assert CompassGaitParams(static_friction=0.4).dynamic_friction == pytest.approx(0.38)
    with pytest.raises(ValueError, match=r"dynamic_friction must lie in \[0.0, 0.5\]"):
        CompassGaitParams(static_friction=0.5, dynamic_friction=0.6)
    with pytest.raises(ValueError, match="dynamic_friction must lie"):
        CompassGaitParams(dynamic_friction=-0.1)
    with pytest.raises(ValueError, match="not both"):
        CompassGaitParams(friction=0.5, static_friction=0.6)
    with pytest.raises(ValueError, match="foot_contact must be one of"):
        CompassGaitParams(foot_contact="soft")
    with pytest.raises(ValueError, match="foot_contact"):
        CompassGaitEnv(foot_contact="slide")


def test_a_sliding_walker_with_still_legs_is_a_block_on_an_incline():
    """Legs along gravity (θ = −γ) held still by the torques that make θ̈ = 0 for the block's deceleration: the foot
    slides as a block, a = g (sin γ − μd cos γ), stops after v0² / (2|a|) and sticks (tan γ < μs); friction
    dissipates μd N d, what the walker's energy lost. (The still legs are an unstable equilibrium: rounding errors
    grow by e^{2 t} or so, hence the short slide.)"""
    gamma, mu_d, v0 = 0.05, 0.1, 0.5
    params = CompassGaitParams(slope=gamma, static_friction=0.3, dynamic_friction=mu_d, foot_contact="slide_and_roll")
    p = params.as_array()
    g, mtot = params.gravity, params.total_mass
    m, L, a_com = params.leg_mass, params.leg_length, params.leg_com
    b = L - a_com
    k = (params.hip_mass + m) * L + m * a_com
    accel = g * (math.sin(gamma) - mu_d * math.cos(gamma))
    s = sliding_walker(params, -gamma, v0)
    # θ̈ = 0 with Ä = (a, 0), the legs along gravity (no gravity torque): the legs' rows of moving_foot_solve.
    u = np.zeros(N_INPUT)
    u[U_HIP] = -m * b * math.cos(gamma) * accel
    u[U_STANCE_ANKLE] = k * math.cos(gamma) * accel + u[U_HIP]
    normal = mtot * g * math.cos(gamma)
    assert abs(u[U_STANCE_ANKLE]) < params.toe_length * normal  # the centre of pressure stays in the foot
    dd1, dd2, ddc, ddb, fx, fy = moving_foot_solve(s, u, p, *SCRATCH)
    assert (dd1, dd2, ddb) == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert ddc == pytest.approx(accel, rel=1e-12) and fy == pytest.approx(normal, rel=1e-12)
    assert fx == pytest.approx(-mu_d * normal, rel=1e-12)

    e0 = analysis.walker_energy(s, p)
    t_stop = v0 / -accel
    dt = 0.01
    t = 0.0
    while s[wk.MODE] == wk.MOVING:
        wk.walker_step(s, u, p, dt, dt)
        t += dt
        if s[wk.MODE] == wk.MOVING:  # the legs still, so the torques do no work: friction takes what is lost
            assert s[DFOOT_X] == pytest.approx(v0 + accel * t, abs=1e-9)
            assert analysis.walker_energy(s, p) - e0 == pytest.approx(-s[FRICTION_LOSS], abs=1e-9)
    assert t_stop <= t < t_stop + dt and s[wk.MODE] == wk.SINGLE
    distance = v0 * v0 / (-2.0 * accel)
    assert wk.slip_distance(s) == pytest.approx(distance, abs=1e-9)
    assert s[wk.STANCE_X] == pytest.approx(distance, abs=1e-9)
    assert s[FRICTION_LOSS] == pytest.approx(mu_d * normal * distance, rel=1e-9)


def passive_sliding_run(dt, friction=0.12, duration=0.6):
    """The thesis' passive gait on 3° with a low friction: its stance foot slides and sticks within the step."""
    params = CompassGaitParams(slope=math.radians(3.0), friction=friction, foot_contact="slide_and_roll")
    p = params.as_array()
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = THESIS_PASSIVE_STATE
    u = np.zeros(N_INPUT)
    trace = [(0.0, s.copy())]
    for k in range(int(round(duration / dt))):
        wk.walker_step(s, u, p, dt, 0.01)
        trace.append(((k + 1) * dt, s.copy()))
    return params, trace


def test_passive_sliding_conserves_energy_plus_friction_work_until_the_heel_strike():
    params, trace = passive_sliding_run(0.01)
    p = params.as_array()
    e0 = analysis.walker_energy(trace[0][1], p)
    slid = False
    for _, s in trace:
        if s[wk.HEEL_STRUCK] or s[wk.MODE] == wk.FALLEN:
            break
        slid |= bool(s[wk.SLIPPED])
        assert analysis.walker_energy(s, p) + s[FRICTION_LOSS] == pytest.approx(e0, abs=1e-9)
    assert slid and s[FRICTION_LOSS] > 0.0


def test_stick_slip_events_are_located_independently_of_the_control_step():
    _, coarse = passive_sliding_run(0.01, duration=0.42)
    _, fine = passive_sliding_run(0.0042 / 1.0, duration=0.42)
    a, b = coarse[-1][1], fine[-1][1]
    assert coarse[-1][0] == pytest.approx(fine[-1][0])
    assert wk.slip_distance(a) > 0.0
    np.testing.assert_allclose(a[:wk.N_WALKER - 2], b[:wk.N_WALKER - 2], atol=1e-9)
    assert wk.slip_distance(a) == pytest.approx(wk.slip_distance(b), abs=1e-9)


def test_a_rigid_walker_falls_where_the_sliding_one_slides():
    kwargs = dict(task="Passive", friction=0.12, init_state=THESIS_PASSIVE_STATE)
    rigid = CompassGaitEnv(**kwargs)
    rigid.reset(seed=0)
    _, _, terminated, _, info = rigid.step(np.zeros(3))
    assert terminated and info["fall_reason"] == "slip"
    sliding = CompassGaitEnv(foot_contact="slide_and_roll", **kwargs)
    sliding.reset(seed=0)
    _, _, terminated, _, info = sliding.step(np.zeros(3))
    assert not terminated and info["slip"] and info["slip_distance"] > 0.0 and info["friction_work"] > 0.0
    assert info["slip_velocity"] != 0.0 and info["phase"] == "single" and info["fall_reason"] == ""

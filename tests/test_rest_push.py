"""A rear-ankle push from standing on two flat feet (thesis ch. 5.1.4 and rule 1 of ch. 7) over the torque range.

Standing symmetrically at ±α with no other torque, the statics give the rear foot's normal force
``R_ry = W / 2 + τ / (2 L sin α)`` (W the weight, τ the push): the rear centre of pressure reaches the toe at
``τ_on = (toe W / 2) / (1 − toe / (2 L sin α))`` and the front foot unloads at ``τ_lift = W L sin α``.
"""

import math

import numpy as np
import pytest

from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import N_INPUT, TH_ST, TH_SW, U_TRAILING_ANKLE
from biped_envs.models.params import CompassGaitParams

PARAMS = CompassGaitParams()
WEIGHT = PARAMS.total_mass * PARAMS.gravity
TOE = PARAMS.foot_length / 2  # the ankle is mid-foot


def push_from_rest(half_angle: float, torque: float, control_steps: int = 1) -> np.ndarray:
    s = wk.new_walker_state()
    s[TH_ST], s[TH_SW] = -half_angle, half_angle
    s[wk.MODE] = wk.REST
    u = np.zeros(N_INPUT)
    u[U_TRAILING_ANKLE] = -torque  # a push-off is a negative ankle torque
    for _ in range(control_steps):
        wk.walker_step(s, u, PARAMS.as_array(), 0.01, 0.01)
    return s


@pytest.mark.parametrize("half_angle", [0.2, 0.3])
def test_a_push_below_the_onset_leaves_the_walker_standing(half_angle):
    onset = TOE * WEIGHT / 2 / (1 - TOE / (2 * PARAMS.leg_length * math.sin(half_angle)))
    for torque in np.linspace(0.0, 0.99 * onset, 12):
        s = push_from_rest(half_angle, torque, control_steps=5)
        assert s[wk.MODE] == wk.REST, torque


@pytest.mark.parametrize("half_angle", [0.2, 0.3])
def test_a_push_beyond_the_onset_raises_the_rear_heel_at_once_up_to_ten_times_the_lift_torque(half_angle):
    """Until this was fixed a push beyond ``τ_lift`` (39.0 N·m at α = 0.2) put the walker on its flat rear foot, whose
    single-support dynamics drive the released front foot back into the ground: a zero-speed "heel strike" at once
    returned it to rest, and it stood still with neither motion nor fall."""
    sin_a = math.sin(half_angle)
    onset = TOE * WEIGHT / 2 / (1 - TOE / (2 * PARAMS.leg_length * sin_a))
    lift = WEIGHT * PARAMS.leg_length * sin_a
    assert onset == pytest.approx(23.64 if half_angle == 0.2 else 19.72, abs=0.01)
    assert lift == pytest.approx(38.98 if half_angle == 0.2 else 57.98, abs=0.01)
    for torque in np.linspace(1.01 * onset, 10 * lift, 60):
        s = push_from_rest(half_angle, torque)
        assert s[wk.MODE] in (wk.PUSH_OFF, wk.FALLEN), torque
        assert s[wk.STEPS] == 0, torque
        assert s[TH_ST] == -half_angle or s[wk.MODE] == wk.PUSH_OFF  # the front leg stays the stance leg
        if torque > lift:  # the four-bar lifts the unloaded front foot: rule 1's large push
            assert wk.FALL_REASONS[int(s[wk.FALL_REASON])] == "lift_off", torque

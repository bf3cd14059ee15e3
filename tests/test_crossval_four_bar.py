"""The four-bar push-off of thesis ch. 6.5, with MuJoCo in ADAMS' place: the analytic four-bar and the footed MuJoCo
walker from the same rest pose under the same rear-ankle torque (scripts/crossval_four_bar.py)."""

import math

import numpy as np
import pytest
from conftest import load_script

HALF_ANGLE, TORQUE_FACTOR = 0.2, 1.2
WEIGHT = 20.0 * 9.81  # N: the walker's weight (hip 10 kg, legs 5 kg each)


CROSSVAL = load_script("crossval_four_bar")


@pytest.fixture(scope="module")
def case():
    return CROSSVAL.run(HALF_ANGLE, TORQUE_FACTOR)


def test_the_push_off_torque_is_beyond_the_onset_and_the_analytic_phase_ends_in_a_front_foot_slip(case):
    params, torque, analytic, _, _ = case
    assert torque == pytest.approx(TORQUE_FACTOR * CROSSVAL.onset_torque(params, HALF_ANGLE))
    assert torque < 0.0  # a push-off is a negative ankle torque
    # With a constant torque the front foot unloads until it leaves its friction cone, 0.56 s after the onset.
    assert analytic.end == "slip"
    assert analytic.times[-1] == pytest.approx(0.558, abs=0.01)
    assert math.degrees(analytic.channel("beta")[-1]) > 15.0  # the rear heel rose 18°


def test_mujoco_stays_in_the_four_bar_through_the_analytic_push_off(case):
    *_, comparison = case
    assert comparison.phase_fraction >= 0.98  # its front foot lifts 8 ms before the analytic one slips


def test_link_angles_agree_within_two_degrees_over_the_push_off(case):
    *_, comparison = case
    assert comparison.angle_deg <= 2.0  # measured 0.21°, with the envs' own contact


def test_angular_accelerations_agree_within_half_a_radian_per_second_squared(case):
    """Against β̈ growing from 1.6 to 5.0 rad/s²: 15 % of the smallest (measured 0.26 rad/s²)."""
    *_, comparison = case
    assert comparison.acceleration <= 0.5


def test_ground_reactions_and_slip_condition_agree_within_one_and_a_half_percent_of_the_weight(case):
    """MuJoCo's contacts are soft: a foot at the end of a turning leg drifts at ω² L against its regularisation, which
    moves up to 2 N of load onto the front foot as the legs speed up (measured 1.94 N front, 1.78 N rear, 1.78 N in
    the slip condition; 1.5 % of the weight is 2.9 N)."""
    *_, comparison = case
    tolerance = 0.015 * WEIGHT
    assert comparison.front_reaction <= tolerance
    assert comparison.rear_reaction <= tolerance
    assert comparison.slip_condition <= tolerance


def test_both_contacts_stick_in_both_models_until_the_front_foot_nears_its_cone(case):
    params, _, analytic, mujoco_record, comparison = case
    inner = slice(0, comparison.samples - round(CROSSVAL.END_MARGIN / CROSSVAL.SAMPLE_DT))
    for record in (analytic, mujoco_record):
        slip = CROSSVAL.slip_condition(record, params.friction)[inner]
        assert np.all(slip < 0.0)

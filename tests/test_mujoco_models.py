"""MuJoCo walkers: parameters, compiled models, the MujocoWalker adapter's conventions, and the passive compass
twin against the analytic compass gait."""

import math
import os

if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen rendering needs EGL

import mujoco
import numpy as np
import pytest
from conftest import load_script

from biped_envs.mujoco import (
    CompassParams,
    KneeParams,
    MujocoWalker,
    TorsoParams,
    build_model,
    make_params,
)
from biped_envs.mujoco.models import CONTACT_RADIUS

KINDS = ("compass", "footed", "knee", "torso")
SLOPE_3DEG = math.radians(3.0)
G = 9.81


CROSSVAL = load_script("crossval_passive_compass")


def compass_mass_matrix(theta_st, theta_sw, p=CompassParams()):
    """Thesis eq. 3.15 in absolute leg angles (docs/conventions.md)."""
    b = p.leg_mass_from_hip
    coupling = -p.leg_mass * p.leg_length * b * math.cos(theta_st - theta_sw)
    return np.array([
        [(p.hip_mass + p.leg_mass) * p.leg_length ** 2 + p.leg_mass * p.leg_com ** 2, coupling],
        [coupling, p.leg_mass * b ** 2],
    ])


def rate_change_per_second(walker, state, **torques):
    """(Δθ̈_st, Δθ̈_sw): what the torques add to the leg accelerations over one control step from ``state``."""
    walker.set_gait_state(*state)
    walker.step()
    passive = walker.gait_state()[2:]
    walker.set_gait_state(*state)
    walker.apply_torques(**torques)
    walker.step()
    return (walker.gait_state()[2:] - passive) / walker.dt


def walk_to_first_heel_strike(walker, state, max_time=1.5):
    walker.set_gait_state(*state)
    for _ in range(round(max_time / walker.dt)):
        walker.step()
        if walker.heel_strike:
            return
    raise AssertionError("no heel strike")


@pytest.fixture(scope="module")
def analytic_gait():
    return CROSSVAL.analytic_passive_gait(SLOPE_3DEG)


# ------------------------------------------------------------------------------------------------ parameters
@pytest.mark.parametrize("kind", KINDS)
def test_each_model_builds_with_its_defaults(kind):
    params = make_params(kind)
    model = build_model(params)
    assert model.opt.timestep == pytest.approx(0.002)
    assert float(np.sum(model.body_mass)) == pytest.approx(params.total_mass, rel=1e-12)
    assert model.geom_friction[model.geom("floor").id, 0] == pytest.approx(0.8)


@pytest.mark.parametrize(
    "kind, name, value, allowed",
    [
        ("compass", "hip_mass", -1.0, r"hip_mass must lie in \(0.0, 10000.0\]"),
        ("compass", "leg_mass", 0.0, r"leg_mass must lie in \(0.0, 10000.0\]"),
        ("compass", "leg_length", 0.0, r"leg_length must lie in \(0.0, 100.0\]"),
        ("compass", "leg_com", 1.2, r"leg_com must lie in \(0.0, 1.0\)"),
        ("compass", "friction", -0.1, r"friction must lie in \(0.0, 10.0\]"),
        ("footed", "foot_length", 1.5, r"foot_length must lie in \(0.0, 1.0\)"),
        ("footed", "ankle_from_heel", 0.4, r"ankle_from_heel must lie in \[0.0, 0.3\]"),
        ("knee", "foot_mass", -2.0, r"foot_mass must lie in \(0.0, 10000.0\]"),
        ("knee", "knee_height", 1.0, r"knee_height must lie in \(0.0, 1.0\)"),
        ("knee", "foot_length", 1.0, r"foot_length must lie in \(0.0, 1.0\)"),
        ("torso", "torso_length", 0.0, r"torso_length must lie in \(0.0, 100.0\]"),
    ],
)
def test_bad_parameters_raise_naming_the_parameter_and_its_range(kind, name, value, allowed):
    with pytest.raises(ValueError, match=allowed):
        make_params(kind, **{name: value})


def test_unknown_parameter_is_a_type_error_listing_the_known_ones():
    with pytest.raises(TypeError, match="has no parameter"):
        make_params("compass", foot_length=0.3)


def test_compass_masses_and_lengths_in_the_compiled_model_equal_the_kwargs():
    p = CompassParams(hip_mass=12.0, leg_mass=4.0, leg_length=0.9, leg_com=0.3, friction=0.6)
    m = build_model(p)
    assert m.body_mass[m.body("hip").id] == pytest.approx(12.0)
    for side in "ab":
        leg = m.body(f"leg_{side}").id
        assert m.body_mass[leg] == pytest.approx(4.0)
        # the leg mass sits a = 0.3 m above the foot, i.e. L - a = 0.6 m below the hip
        assert m.body_ipos[leg] == pytest.approx([0.0, 0.0, -0.6], abs=1e-12)
        foot = m.geom(f"foot_{side}").id
        assert m.geom_pos[foot][2] - m.geom_size[foot][0] == pytest.approx(-0.9, abs=1e-12)
        assert m.geom_friction[foot, 0] == pytest.approx(0.6)
    assert m.body_pos[m.body("hip").id][2] == pytest.approx(0.9)


def test_knee_and_torso_masses_and_lengths_in_the_compiled_model_equal_the_kwargs():
    p = TorsoParams(thigh_mass=0.4, shank_mass=0.3, foot_mass=1.5, knee_height=0.45, foot_length=0.25,
                    ankle_from_heel=0.08, torso_mass=6.0, torso_length=0.6)
    m = build_model(p)
    for side in "ab":
        assert m.body_mass[m.body(f"thigh_{side}").id] == pytest.approx(0.4)
        assert m.body_mass[m.body(f"shank_{side}").id] == pytest.approx(0.3)
        assert m.body_mass[m.body(f"foot_{side}").id] == pytest.approx(1.5)
        assert m.body_pos[m.body(f"shank_{side}").id][2] == pytest.approx(-0.55)  # thigh: L - knee height
        assert m.body_pos[m.body(f"foot_{side}").id][2] == pytest.approx(-0.45)  # the knee above the ankle
        heel, toe = m.geom_pos[m.geom(f"heel_{side}").id], m.geom_pos[m.geom(f"toe_{side}").id]
        assert (heel[0], toe[0]) == pytest.approx((-0.08, 0.17))
        assert heel[2] - CONTACT_RADIUS == pytest.approx(0.0)  # the sole is level with the ankle
        assert m.jnt_limited[m.joint(f"knee_{side}").id]
        assert m.jnt_range[m.joint(f"knee_{side}").id][0] == 0.0  # the one-way stop at the straight knee
    assert m.body_mass[m.body("torso").id] == pytest.approx(6.0)
    assert m.body_ipos[m.body("torso").id] == pytest.approx([0.0, 0.0, 0.6])


@pytest.mark.parametrize("kind", ("footed", "knee", "torso"))
def test_each_foot_has_the_pitch_inertia_of_its_sole_about_mid_sole(kind):
    params = make_params(kind)
    m = build_model(params)
    for side in "ab":
        foot = m.body(f"foot_{side}").id
        assert m.body_ipos[foot][0] == pytest.approx(0.5 * params.foot_length - params.ankle_from_heel)
        # a uniform box 0.30 m long and 1 cm thick: m (l² + h²) / 12
        expected = params.foot_mass * (params.foot_length ** 2 + (2 * CONTACT_RADIUS) ** 2) / 12.0
        assert m.body_inertia[foot][1] == pytest.approx(expected, rel=1e-9)


def test_knee_walker_defaults_are_table_6_1():
    p = KneeParams()
    assert p.thigh_mass + p.shank_mass == pytest.approx(0.5)  # leg mass
    assert (p.foot_mass, p.leg_length, p.foot_length, p.ankle_from_heel, p.knee_height, p.friction) == (
        2.0, 1.0, 0.30, 0.10, 0.50, 0.8)


# --------------------------------------------------------------------------------------------- gait state
@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("stance_leg", ("a", "b"))
def test_set_gait_state_then_gait_state_round_trips(kind, stance_leg):
    walker = MujocoWalker(kind)
    state = np.array([-0.23, 0.31, 1.17, -0.42])
    walker.set_gait_state(*state, stance_leg=stance_leg)
    assert walker.stance_leg == stance_leg
    assert np.max(np.abs(walker.gait_state() - state)) <= 1e-9
    assert walker.ankle_x()["ab".index(stance_leg)] == pytest.approx(0.0, abs=1e-12)  # the stance foot at x = 0 ...
    assert walker.foot_contacts()[0].in_contact  # ... on the ground


@pytest.mark.parametrize("kind", ("footed", "knee", "torso"))
def test_set_gait_state_puts_both_feet_flat(kind):
    walker = MujocoWalker(kind)
    walker.set_gait_state(-0.2, 0.25, 1.0, 0.3)
    for side in "ab":
        foot_z_axis = walker.data.xmat[walker.model.body(f"foot_{side}").id].reshape(3, 3)[:, 2]
        assert foot_z_axis == pytest.approx([0.0, 0.0, 1.0], abs=1e-12)


def test_hip_position_and_velocity_follow_the_stance_leg():
    walker = MujocoWalker("footed")
    walker.set_gait_state(-0.2, 0.2, 1.1, 0.4)
    assert walker.hip_position() == pytest.approx([math.sin(-0.2), math.cos(0.2)], abs=2e-9)
    assert walker.hip_velocity() == pytest.approx([math.cos(0.2) * 1.1, math.sin(0.2) * 1.1], abs=1e-12)


# ----------------------------------------------------------------------------------------------- torques
# Stance leg 0.05 rad past the normal, the swing foot 1 cm above the ground ahead of it: single support.
# The rates are measured over one 10 ms control step: in its first 2 ms physics step the soft contact (impedance 0.9
# at the surface) takes up a fixed part of a torque step, 1.5 % of the added rate after 2 ms, 0.3 % after 10 ms.
SINGLE_SUPPORT_STATE = (0.05, -0.15, 0.0, 0.0)


def test_positive_stance_ankle_torque_accelerates_the_compass_stance_leg_forward():
    walker = MujocoWalker("compass")
    added = rate_change_per_second(walker, SINGLE_SUPPORT_STATE, stance_ankle=5.0)
    expected = np.linalg.solve(compass_mass_matrix(*SINGLE_SUPPORT_STATE[:2]), [5.0, 0.0])
    assert added[0] > 0.0
    assert added == pytest.approx(expected, rel=0.01)


def test_positive_hip_torque_accelerates_the_compass_swing_leg_forward_with_its_reaction_on_the_stance_leg():
    walker = MujocoWalker("compass")
    added = rate_change_per_second(walker, SINGLE_SUPPORT_STATE, hip=5.0)
    expected = np.linalg.solve(compass_mass_matrix(*SINGLE_SUPPORT_STATE[:2]), [-5.0, 5.0])
    assert added[1] > 0.0
    assert added == pytest.approx(expected, rel=0.01)


def test_torque_signs_hold_after_the_legs_swap_at_a_heel_strike(analytic_gait):
    walker = MujocoWalker("compass", slope=SLOPE_3DEG, control_dt=0.002)
    walk_to_first_heel_strike(walker, analytic_gait.state)
    assert walker.stance_leg == "b"
    walker.step()
    before = walker.gait_state()
    walker.step()
    passive = walker.gait_state()[2:]
    walk_to_first_heel_strike(walker, analytic_gait.state)
    walker.step()
    walker.apply_torques(hip=5.0, stance_ankle=5.0)
    walker.step()
    added = (walker.gait_state()[2:] - passive) / walker.dt
    expected = np.linalg.solve(compass_mass_matrix(*before[:2]), [5.0 - 5.0, 5.0])
    assert added == pytest.approx(expected, rel=0.02, abs=0.02)


def test_positive_stance_ankle_torque_accelerates_the_footed_stance_leg_and_moves_the_cop_behind_the_ankle():
    walker = MujocoWalker("footed", control_dt=0.002)
    added = rate_change_per_second(walker, SINGLE_SUPPORT_STATE, stance_ankle=5.0)
    assert added[0] > 0.0
    stance, _ = walker.foot_contacts()
    # docs/conventions.md: z = -τ/N from the ankle (exact for a massless foot; this one weighs 0.05 kg)
    assert stance.cop_x - walker.ankle_x()[0] == pytest.approx(-5.0 / stance.normal_force, abs=5e-4)


def test_ankle_push_off_puts_the_zmp_towards_the_toe_inside_the_foot():
    walker = MujocoWalker("footed")
    walker.set_gait_state(*SINGLE_SUPPORT_STATE)
    walker.apply_torques(stance_ankle=-5.0)
    walker.step()
    stance, swing = walker.foot_contacts()
    assert walker.phase == "single" and not swing.in_contact
    assert walker.zmp() == pytest.approx(5.0 / stance.normal_force, abs=5e-4)
    assert walker.zmp_in_support()


@pytest.mark.parametrize("stance_leg", ("a", "b"))
def test_torso_walker_torques_are_couples_on_the_legs_the_convention_names(stance_leg):
    """Each hinge's generalized force is the sum of the torques on the bodies it carries: hip (3 N m on the
    swing thigh, reaction on the stance thigh), torso (2 N m on the torso, reaction on the stance thigh),
    stance ankle (1.5 N m on the stance shank, reaction on its foot), stance knee (0.7 N m on the stance
    shank, reaction on its thigh)."""
    walker = MujocoWalker("torso")
    walker.set_gait_state(*SINGLE_SUPPORT_STATE, stance_leg=stance_leg)
    walker.apply_torques(hip=3.0, stance_ankle=1.5, stance_knee=0.7, torso=2.0)
    walker.step()

    def generalized_force(joint):
        return walker.data.qfrc_actuator[walker.model.joint(joint).dofadr[0]]

    # rooty carries everything: the couples cancel. hip carries thigh b; torso carries the torso.
    assert generalized_force("rooty") == pytest.approx(0.0, abs=1e-12)
    assert generalized_force("hip") == pytest.approx(3.0 if stance_leg == "a" else -3.0 - 2.0)
    assert generalized_force("torso") == pytest.approx(2.0)
    assert generalized_force(f"knee_{stance_leg}") == pytest.approx(0.7)
    assert generalized_force(f"ankle_{stance_leg}") == pytest.approx(-1.5)  # the hinge carries the foot


def test_a_passively_swinging_foot_is_held_level_within_a_quarter_degree(analytic_gait):
    """The levelling servo's target leads the shank and feeds the foot's gravity moment forward; without them the
    foot lagged the passive swing by up to 0.041 rad and landed 0.034 rad toe-down (10 mm at the toe). What is left
    is the lag of a 100 rad/s servo behind the swing's acceleration (measured 0.0039 rad)."""
    walker = MujocoWalker("footed", slope=SLOPE_3DEG)
    walker.set_gait_state(*analytic_gait.state)
    m, d = walker.model, walker.data
    pitches = []
    for _ in range(100):
        walker.step()
        if walker.heel_strike:
            break
        pitches.append(sum(d.qpos[m.joint(name).qposadr[0]] for name in ("rooty", "hip", "ankle_b")))
    assert walker.heel_strike and len(pitches) > 60
    assert max(abs(p) for p in pitches[5:]) < 5e-3


def test_trailing_ankle_torque_acts_only_while_the_trailing_foot_is_on_the_ground():
    walker = MujocoWalker("footed")

    def trailing_ankle_force():
        return walker.data.qfrc_actuator[walker.model.joint("ankle_b").dofadr[0]]

    walker.set_rest_pose(0.2)
    walker.apply_torques(trailing_ankle=3.0)
    walker.step()
    assert trailing_ankle_force() == pytest.approx(-3.0)
    walker.set_gait_state(*SINGLE_SUPPORT_STATE)
    walker.apply_torques(trailing_ankle=3.0)
    walker.step()
    assert abs(trailing_ankle_force()) < 0.05  # only the servo levelling the 0.05 kg foot in the air


def test_knee_and_torso_torques_are_refused_by_walkers_without_them():
    with pytest.raises(ValueError, match="no knees"):
        MujocoWalker("footed").apply_torques(swing_knee=1.0)
    with pytest.raises(ValueError, match="no torso"):
        MujocoWalker("knee").apply_torques(torso=1.0)


def test_knee_flexes_under_a_positive_knee_torque_and_stops_at_straight_under_a_negative_one():
    walker = MujocoWalker("knee")
    for torque, sign in ((2.0, 1.0), (-2.0, 0.0)):
        walker.set_gait_state(*SINGLE_SUPPORT_STATE)
        walker.apply_torques(swing_knee=torque)
        for _ in range(5):
            walker.step()
        knee = walker.data.qpos[walker.model.joint("knee_b").qposadr[0]]
        if sign > 0:
            assert knee > 0.05
        else:
            assert knee == pytest.approx(0.0, abs=2e-3)  # the one-way stop holds it straight


# ---------------------------------------------------------------------------------------- contacts, ZMP
def test_compass_standing_on_both_feet_carries_its_weight_with_the_zmp_midway():
    walker = MujocoWalker("compass")
    walker.set_rest_pose(0.2)
    for _ in range(20):
        walker.step()
    stance, trailing = walker.foot_contacts()
    weight = walker.params.total_mass * G
    assert walker.phase == "double"
    assert stance.normal_force + trailing.normal_force == pytest.approx(weight, rel=1e-6)
    assert stance.normal_force == pytest.approx(trailing.normal_force, rel=1e-6)
    # the feet are 2 (L - r) sin 0.2 apart; the walker's centre of mass is midway
    half_span = (walker.params.leg_length - CONTACT_RADIUS) * math.sin(0.2)
    assert walker.zmp() == pytest.approx(-half_span, abs=1e-5)
    assert walker.zmp_in_support()
    assert stance.slip_speed < 1e-4  # static friction holds the feet (MuJoCo's soft friction creeps micrometres)


def test_a_ground_couple_under_the_compass_point_foot_moves_the_zmp_out_of_its_support():
    walker = MujocoWalker("compass")
    walker.set_gait_state(*SINGLE_SUPPORT_STATE)
    walker.apply_torques(stance_ankle=4.0)
    walker.step()
    stance, _ = walker.foot_contacts()
    assert walker.zmp() == pytest.approx(-4.0 / stance.normal_force, rel=1e-9)
    assert not walker.zmp_in_support()


def test_a_walker_in_the_air_reports_no_contact_and_a_zero_zmp_outside_the_support():
    walker = MujocoWalker("knee")
    walker.set_gait_state(0.0, 0.0, 0.0, 0.0)
    walker.data.qpos[1] += 0.2
    mujoco.mj_forward(walker.model, walker.data)
    walker.step()
    assert not any(c.in_contact for c in walker.foot_contacts())
    assert (walker.zmp(), walker.zmp_in_support()) == (0.0, False)


# ------------------------------------------------------------------------------- pushes and positive work
def free_floating(kind):
    """A walker 0.5 m above the ground without gravity: only what the test applies moves it."""
    walker = MujocoWalker(kind)
    walker.model.opt.gravity[:] = 0.0
    walker.set_gait_state(0.1, -0.2, 0.0, 0.0)
    walker.data.qpos[1] += 0.5
    mujoco.mj_forward(walker.model, walker.data)
    return walker


def test_a_push_gives_the_walker_its_impulse_along_the_ground():
    walker = free_floating("compass")
    walker.apply_push(40.0, 0.05)
    for _ in range(10):
        walker.step()
    mujoco.mj_subtreeVel(walker.model, walker.data)
    centre_of_mass_velocity = walker.data.subtree_linvel[walker.model.body("hip").id]
    assert centre_of_mass_velocity[0] == pytest.approx(40.0 * 0.05 / walker.params.total_mass, rel=1e-3)


def test_positive_work_of_a_hip_torque_from_rest_is_the_kinetic_energy_it_gives():
    walker = free_floating("compass")
    walker.apply_torques(hip=2.0)
    work = 0.0
    for _ in range(20):
        walker.step()
        work += walker.step_positive_work
    mass_matrix = np.zeros((walker.model.nv, walker.model.nv))
    mujoco.mj_fullM(walker.model, walker.data, mass_matrix)
    kinetic_energy = 0.5 * walker.data.qvel @ mass_matrix @ walker.data.qvel
    assert work == pytest.approx(kinetic_energy, rel=0.02)
    walker.apply_torques(hip=-2.0)  # braking: negative power counts as no work
    walker.step()
    assert walker.step_positive_work == 0.0


# -------------------------------------------------------------------------------------- scuffing, strikes
def first_step_log(ignore_scuffing, analytic_gait, control_steps=90):
    """Per control step: (swing foot collides, its lowest point's height, its lead over the stance foot,
    its normal force, heel strike)."""
    walker = MujocoWalker("compass", slope=SLOPE_3DEG, ignore_scuffing=ignore_scuffing)
    walker.set_gait_state(*analytic_gait.state)
    log = []
    for _ in range(control_steps):
        stance = 0 if walker.stance_leg == "a" else 1
        walker.step()
        swing_geom = walker.model.geom("foot_b" if stance == 0 else "foot_a").id
        ankle_x = walker.ankle_x()
        log.append((walker.swing_foot_collides() if not walker.heel_strike else True,
                    walker.data.geom_xpos[swing_geom, 2] - CONTACT_RADIUS,
                    ankle_x[1 - stance] - ankle_x[stance],
                    walker.foot_contacts()[0 if walker.heel_strike else 1].normal_force,
                    walker.heel_strike))
        if walker.heel_strike:
            break
    return log


def test_compass_swing_foot_passes_through_the_ground_at_mid_swing_without_touching_it(analytic_gait):
    log = first_step_log(True, analytic_gait)
    below = [row for row in log if row[1] < -1e-3]
    assert below, "the analytic swing foot dips up to 3.6 mm below the ground at mid-swing"
    assert all(not collides and force == 0.0 and lead < 0.0 for collides, _, lead, force, _ in below)
    assert log[-1][4]  # and the step ends in a heel strike


def test_compass_swing_foot_collides_again_once_ahead_of_the_stance_foot_and_above_the_ground(analytic_gait):
    log = first_step_log(True, analytic_gait)
    switched_on = next(i for i in range(1, len(log)) if log[i][0] and not log[i - 1][0])
    _, height, lead, _, _ = log[switched_on]
    assert lead > 0.0 and height > 0.0
    assert not (log[switched_on - 1][2] > 0.0 and log[switched_on - 1][1] > 0.0)
    strike = len(log) - 1
    assert log[strike][4] and log[strike][2] == pytest.approx(analytic_gait.step_length, rel=0.05)
    assert (strike - switched_on) * 0.01 > 0.3  # on well before the foot comes down


def test_without_the_scuffing_rule_the_compass_stubs_its_toe_and_its_first_step_is_a_shuffle(analytic_gait):
    log = first_step_log(False, analytic_gait, control_steps=150)
    assert log[-1][4]
    assert log[-1][2] < 0.05  # the stubbed swing foot lands beside the stance foot, not 0.54 m ahead of it


# -------------------------------------------------------------------------------- passive cross-validation
@pytest.fixture(scope="module")
def passive_mujoco_walk(analytic_gait):
    return CROSSVAL.mujoco_passive_walk(analytic_gait.state, SLOPE_3DEG, steps=20)


def test_mujoco_compass_walks_twenty_passive_steps_from_the_analytic_limit_cycle(passive_mujoco_walk):
    assert not passive_mujoco_walk.fell
    assert passive_mujoco_walk.steps >= 20


def test_passive_step_period_is_within_5_percent_of_the_analytic_one(passive_mujoco_walk, analytic_gait):
    assert analytic_gait.period == pytest.approx(0.7343, abs=1e-3)  # Goswami et al. 1996: ≈ 0.73 s
    assert passive_mujoco_walk.period == pytest.approx(analytic_gait.period, rel=0.05)


def test_passive_step_length_is_within_5_percent_of_the_analytic_one(passive_mujoco_walk, analytic_gait):
    assert passive_mujoco_walk.step_length == pytest.approx(analytic_gait.step_length, rel=0.05)


def test_heel_strikes_alternate_the_stance_leg(analytic_gait):
    walker = MujocoWalker("compass", slope=SLOPE_3DEG)
    walker.set_gait_state(*analytic_gait.state)
    stance_legs = []
    for _ in range(400):
        walker.step()
        if walker.heel_strike:
            stance_legs.append(walker.stance_leg)
    assert stance_legs == ["b", "a", "b", "a", "b"]


# ---------------------------------------------------------------------------------------------- rendering
def test_render_rgb_gives_an_image_of_the_requested_size():
    walker = MujocoWalker("torso", slope=SLOPE_3DEG)
    try:
        image = walker.render_rgb(160, 120)
    except Exception as error:  # no OpenGL context on this machine
        pytest.skip(f"offscreen rendering unavailable: {error}")
    finally:
        walker.close()
    assert image.shape == (120, 160, 3) and image.dtype == np.uint8
    assert image.std() > 10.0  # not a blank frame

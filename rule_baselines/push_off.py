"""Rules 1 and 2 of the thesis (ch. 7.1.1): ankle push-off from rest, and bringing the swing leg forward.

Rule 1 (``ankle_push_off``): from zero kinetic energy, drive the rear ankle at a constant angular velocity until the
front leg crosses the vertical and the centre of mass passes the front ankle, keeping every contact inside its
friction cone (eq. 5.1–5.2, 7.1). The ankle rate is the rear foot's pitch rate relative to its leg,
ω = β̇ − θ̇_sw (plantarflexion positive); a rate servo on top of the static onset torque drives it to
``ankle_rate``. Each candidate torque is checked against the model's ground reactions and shrunk until both
contacts are inside ``friction_margin`` of their cones.

Rule 2 (``swing_leg_forward``): before the hip falls, bring the swing leg forward quickly (a PD servo of the hip to
the swing angle −``step_angle``), with a damper at the stance ankle to slow the fall (limited so that the centre of
pressure stays inside the foot); in double support the push-off of rule 1 continues until the centre of mass
passes the front ankle.
"""

from __future__ import annotations

import math

import numpy as np

from biped_envs.models.params import check_range
from rule_baselines.base import OBS_DBETA, OBS_DTH_ST, OBS_DTH_SW, OBS_TH_ST, OBS_TH_SW, RulePolicy
from rule_baselines.model_view import REST, SINGLE, ModelView, affine_root

# Bisection steps when shrinking a torque into the friction cones.
_SHRINK_STEPS = 12


def toe_lift_torque(view: ModelView, hip: float, stance_ankle: float) -> float:
    """The trailing-ankle torque that lifts the rear toe: dorsiflexion until the model's toe normal force is
    slightly negative."""
    target = -0.02 * view.params.total_mass * view.params.gravity
    torque = affine_root(lambda t: view.push_off_reactions(hip, stance_ankle, t)[3], target)
    return max(0.0, torque) if math.isfinite(torque) else 0.0


def weight_shift_torque(view: ModelView) -> float:
    """Front-ankle torque that moves the whole weight onto the front foot while standing, unloading the rear foot.

    At rest the total centre of pressure is the centre of mass's projection whatever the torques, so the rear foot
    unloads when the front foot's centre of pressure reaches it; in a stance narrower than the toe (L sin α < toe
    length) that point is inside the front foot, while a push-off would lift the front foot first."""
    target = -0.02 * view.params.total_mass * view.params.gravity
    return affine_root(lambda t: view.rest_reactions(0.0, t, 0.0)[3], target)


class PushOffLaw:
    """Rule 1's torque law, shared by the rule policies that push off."""

    def __init__(self, view: ModelView, ankle_rate: float, rate_gain: float, friction_margin: float) -> None:
        self.view = view
        self.ankle_rate = check_range("ankle_rate", ankle_rate, 0.0, 20.0, low_open=True)
        self.rate_gain = check_range("rate_gain", rate_gain, 0.0, 1e4)
        self.friction_margin = check_range("friction_margin", friction_margin, 0.0, 1.0, low_open=True)

    def lifts_front_foot(self) -> bool:
        """Standing: would the onset of a push-off unload the front foot (a stance narrower than the toe)?"""
        reactions = self.view.push_off_reactions(0.0, 0.0, 1.05 * self.view.push_off_onset_torque())
        return reactions[1] <= 0.05 * self.view.params.total_mass * self.view.params.gravity

    def finished(self, obs: np.ndarray) -> bool:
        """The front leg has crossed the vertical and the centre of mass has passed the front ankle."""
        return obs[OBS_TH_ST] >= 0.0 and self.view.centre_of_mass_x() >= 0.0

    def rear_ankle_torque(self, obs: np.ndarray, phase: str, hip: float = 0.0, stance_ankle: float = 0.0) -> float:
        onset = self.view.push_off_onset_torque(stance_ankle if phase == REST else 0.0)
        if phase == REST:
            wanted = 1.05 * onset  # just past the onset: the heel starts to rise
        else:
            rate = obs[OBS_DBETA] - obs[OBS_DTH_SW]
            wanted = onset - self.rate_gain * (self.ankle_rate - rate)
        def ok(torque: float) -> bool:
            reactions = (self.view.rest_reactions(hip, stance_ankle, torque) if phase == REST
                         else self.view.push_off_reactions(hip, stance_ankle, torque))
            return self.view.inside_friction_cones(reactions, self.friction_margin)

        return shrink_into(wanted, ok)


def shrink_into(torque: float, ok) -> float:
    """The largest fraction of ``torque`` (bisection on [0, 1]) for which ``ok`` holds, assuming ``ok(0)``."""
    if ok(torque):
        return torque
    low, high = 0.0, 1.0
    for _ in range(_SHRINK_STEPS):
        mid = 0.5 * (low + high)
        if ok(mid * torque):
            low = mid
        else:
            high = mid
    return low * torque


def hip_torque_inside_cone(view: ModelView, hip: float, stance_ankle: float, margin: float) -> float:
    """Shrink a single-support hip torque until the stance foot's reaction is inside ``margin`` of its cone: the
    hip torque's reaction on the stance leg is what slips an unloaded stance foot (thesis ch. 6.2, model B)."""
    mu = margin * view.params.friction

    def ok(torque: float) -> bool:
        fx, fy = view.single_support_reaction(torque, stance_ankle)
        return abs(fx) <= mu * fy

    return shrink_into(hip, ok)


def ankle_torque_inside_foot(view: ModelView, hip: float, wanted: float, margin: float = 0.8) -> float:
    """The stance-ankle torque closest to ``wanted`` that keeps the centre of pressure inside ``margin`` of the foot.

    The normal force is itself linear in the ankle torque, N(τ) = N0 + k τ, so the bounds
    −heel·N(τ) ≤ −τ ≤ toe·N(τ) are solved exactly from two evaluations of the model."""
    heel, toe = margin * view.params.ankle_from_heel, margin * view.params.toe_length
    _, n0 = view.single_support_reaction(hip, 0.0)
    _, n1 = view.single_support_reaction(hip, 1.0)
    k = n1 - n0
    if n0 <= 0.0:
        return 0.0
    upper = heel * n0 / (1.0 - heel * k) if heel * k < 1.0 else np.inf
    lower = -toe * n0 / (1.0 + toe * k) if toe * k > -1.0 else -np.inf
    return float(np.clip(wanted, lower, upper))


class SwingLaw:
    """Rule 2's hip servo: a PD on the swing leg's angle towards ``target`` (−``step_angle``, ahead, by default)."""

    def __init__(self, step_angle: float, hip_stiffness: float, hip_damping: float, retract: bool = False) -> None:
        self.retract = bool(retract)
        self.step_angle = check_range("step_angle", step_angle, 0.0, 1.2, low_open=True)
        self.hip_stiffness = check_range("hip_stiffness", hip_stiffness, 0.0, 1e5)
        self.hip_damping = check_range("hip_damping", hip_damping, 0.0, 1e5)

    def torque(self, obs: np.ndarray, target: float | None = None) -> float:
        target = -self.step_angle if target is None else target
        rate = obs[OBS_DTH_SW]
        if self.retract and target < 0.0 and obs[OBS_TH_SW] < obs[OBS_TH_ST]:
            # Ahead of the stance foot the damper acts on the swing foot's speed over the ground, not on the leg's
            # rate: the leg turns back with the hip's advance, so that the foot comes down nearly at rest.
            rate -= math.cos(obs[OBS_TH_ST]) * obs[OBS_DTH_ST] / math.cos(obs[OBS_TH_SW])
        return self.hip_stiffness * (target - obs[OBS_TH_SW]) - self.hip_damping * rate


class AnklePushOffPolicy(RulePolicy):
    """Rule 1 alone: push off from rest, then apply no torque."""

    name = "ankle_push_off"

    def __init__(self, env, ankle_rate: float = 1.0, rate_gain: float = 40.0, friction_margin: float = 0.9):
        super().__init__(env)
        self.view = ModelView(self.params)
        self.push = PushOffLaw(self.view, ankle_rate, rate_gain, friction_margin)

    def torques(self, obs: np.ndarray) -> np.ndarray:
        phase = self.view.load(obs)
        if phase == SINGLE or self.push.finished(obs):
            return np.zeros(3)
        return np.array([0.0, 0.0, self.push.rear_ankle_torque(obs, phase)])


class SwingLegForwardPolicy(RulePolicy):
    """Rule 2: swing leg forward quickly, stance-ankle damper; push-off continued in double support."""

    name = "swing_leg_forward"

    def __init__(self, env, step_angle: float = 0.25, hip_stiffness: float = 60.0, hip_damping: float = 8.0,
                 ankle_damping: float = 10.0, ankle_rate: float = 1.0, rate_gain: float = 40.0,
                 friction_margin: float = 0.9) -> None:
        super().__init__(env)
        self.view = ModelView(self.params)
        self.push = PushOffLaw(self.view, ankle_rate, rate_gain, friction_margin)
        self.swing = SwingLaw(step_angle, hip_stiffness, hip_damping)
        self.ankle_damping = check_range("ankle_damping", ankle_damping, 0.0, 1e5)

    def torques(self, obs: np.ndarray) -> np.ndarray:
        phase = self.view.load(obs)
        if phase == SINGLE:
            hip = self.swing.torque(obs)
            ankle = ankle_torque_inside_foot(self.view, hip, -self.ankle_damping * obs[OBS_DTH_ST])
            return np.array([hip, ankle, 0.0])
        if self.push.finished(obs):
            hip = self.swing.torque(obs)
            lift = toe_lift_torque(self.view, hip, 0.0) if phase != REST else 0.0
            return np.array([hip, 0.0, lift])
        return np.array([0.0, 0.0, self.push.rear_ankle_torque(obs, phase)])


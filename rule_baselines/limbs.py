"""Knee and torso law of the rules on the MuJoCo knee and torso walkers: a knee gait under the rule's hip torque.

The rules are written for straight legs (thesis ch. 7.1.1); the knee walkers (Table 6.1) have a one-way knee on each
leg, a light thigh and shank (0.25 kg each) and a heavy foot (2 kg). This law makes them walk as the straight-legged
walker the rule assumes:

- **stance knee locked on its stop**: pressed straight with ``knee_hold``, plus the part of the hip's and the torso's
  reactions on the stance thigh that would flex it (a hip torque braking the swing leg, a torso leaning back);
- **swing knee servoed through the swing leg's own dynamics**: the swing leg is a double pendulum hung from the hip
  (:class:`SwingLeg`) whose light thigh sits between the hip motor and the heavy shank and foot. Joint by joint
  its effective inertias are small: the knee's 0.012 kg·m² with the hip free, the hip's 0.05 kg·m² with the knee
  free. A PD on the knee alone with the 10 ms zero-order hold of the control step is unstable there (damping
  ``d·dt/I`` far above 2; docs/rules/knee_gait.md). Here the knee torque is solved from the swing leg's equations
  of motion, given the rule's hip torque, so that the knee follows an acceleration chosen by a PD in acceleration
  units: the leg then answers the hip torque
  with its rigid-leg inertia (2.2 kg·m²), as the rule's hip servo assumes, and the knee's loop gains are
  independent of the inertia;
- **knee target from ground clearance** (the role of the compass gait's ignored scuffing, thesis §3.4.1): while
  the swing foot is behind the stance foot the knee flexes enough to pass it ``clearance`` above the ground; ahead
  of it, enough to hold the ankle at a height tapering from ``clearance`` to below the ground as the swing leg gets
  ``extend_angle`` ahead of the stance leg, so the knee is straight before the heel strike; while it must
  straighten, a hip torque that would bend it (the rule's swing-leg retraction) waits;
- **torso upright**: a PD to the ground normal (thesis Fig. 6.1 C's torso "keeps the CoM within the foot").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from biped_envs.models.params import check_range

# Observation layout (rule_baselines.base; repeated to keep this module free of a circular import).
OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW = 0, 1, 2, 3
OBS_DOUBLE = 6
OBS_STANCE_KNEE, OBS_SWING_KNEE, OBS_DSTANCE_KNEE, OBS_DSWING_KNEE, OBS_TORSO, OBS_DTORSO = range(8, 14)
GRAVITY = 9.81
#: Action entries of the leg torques (hip, stance ankle, trailing ankle) that precede the knees' and the torso's.
N_LEG_TORQUES = 3


@dataclass(frozen=True)
class SwingLeg:
    """A knee walker's swing leg as a double pendulum hung from a fixed hip, its masses the model's point masses.

    Coordinates: the thigh's pitch φ (project convention: the hip end forward about the foot, from the ground normal)
    and the knee flexion q; the shank's pitch is φ + q. The foot is held level by the walker's swing-foot servo, so
    it translates with the ankle without turning: a point mass at the ankle plus the couple its off-ankle weight puts
    on the shank through that servo.

    Attributes:
        thigh_length, shank_length: hip–knee and knee–ankle lengths (m).
        thigh_inertia, shank_inertia: the point masses' moments about the hip on a straight thigh, and about the knee
            (kg·m²): ``a`` = m_t c_t² + (m_s + m_f) l_t², ``b`` = m_s c_s² + m_f l_s².
        coupling: ``(m_s c_s + m_f l_s) l_t`` (kg·m²), the thigh–shank inertia coupling at a straight knee.
        thigh_moment, shank_moment: first mass moments about the hip and the knee (kg·m): ``m_t c_t + (m_s+m_f) l_t``,
            ``m_s c_s + m_f l_s``.
        foot_couple: the foot's weight moment about its ankle (N·m), passed to the shank by the levelling servo.
    """

    thigh_length: float
    shank_length: float
    thigh_inertia: float
    shank_inertia: float
    coupling: float
    thigh_moment: float
    shank_moment: float
    foot_couple: float

    @classmethod
    def from_params(cls, p) -> "SwingLeg":
        """From a ``biped_envs.mujoco.KneeParams`` (or ``TorsoParams``): thigh and shank masses mid-link, the foot's
        mid-sole."""
        lt, ls = p.thigh_length, p.knee_height
        ct, cs = 0.5 * lt, 0.5 * ls
        shank_moment = p.shank_mass * cs + p.foot_mass * ls
        foot_offset = 0.5 * p.foot_length - p.ankle_from_heel  # mid-sole ahead of the ankle
        return cls(thigh_length=lt, shank_length=ls,
                   thigh_inertia=p.thigh_mass * ct ** 2 + (p.shank_mass + p.foot_mass) * lt ** 2,
                   shank_inertia=p.shank_mass * cs ** 2 + p.foot_mass * ls ** 2,
                   coupling=shank_moment * lt,
                   thigh_moment=p.thigh_mass * ct + (p.shank_mass + p.foot_mass) * lt,
                   shank_moment=shank_moment,
                   foot_couple=p.foot_mass * GRAVITY * foot_offset)

    def line_offset(self, q: float) -> tuple[float, float]:
        """Angle from the thigh to the ankle-to-hip line at knee flexion ``q``, and its derivative in ``q``."""
        lt, ls = self.thigh_length, self.shank_length
        offset = math.atan2(ls * math.sin(q), lt + ls * math.cos(q))
        slope = ls * (ls + lt * math.cos(q)) / (lt * lt + ls * ls + 2.0 * lt * ls * math.cos(q))
        return offset, slope

    def flexion_for_length(self, length: float) -> float:
        """Knee flexion (rad) at which the ankle-to-hip distance is ``length`` (0 if that is longer than the leg)."""
        lt, ls = self.thigh_length, self.shank_length
        cos_q = (length * length - lt * lt - ls * ls) / (2.0 * lt * ls)
        return math.acos(min(1.0, max(-1.0, cos_q)))

    def dynamics(self, phi: float, q: float, dphi: float, dq: float) -> tuple[np.ndarray, np.ndarray]:
        """Mass matrix ``M`` and bias ``h`` of ``M (φ̈, q̈) + h = (τ_hip, τ_knee)``: Coriolis and centripetal terms
        less the gravity and foot-couple forces."""
        a, b, c = self.thigh_inertia, self.shank_inertia, self.coupling * math.cos(q)
        s = self.coupling * math.sin(q)
        shank = phi + q
        dshank = dphi + dq
        mass = np.array([[a + b + 2.0 * c, b + c], [b + c, b]])
        shank_force = -GRAVITY * self.shank_moment * math.sin(shank) + self.foot_couple
        thigh_force = -GRAVITY * self.thigh_moment * math.sin(phi)
        centripetal_shank = s * dphi * dphi  # the thigh's rotation flings the shank outwards
        bias = np.array([s * (dphi * dphi - dshank * dshank) - thigh_force - shank_force,
                         centripetal_shank - shank_force])
        return mass, bias


@dataclass(frozen=True)
class KneeGait:
    """Knee (and torso) torques (N·m) for the rule's hip torque on a knee or torso walker (module docstring).

    Attributes:
        leg: the swing leg's model (:meth:`SwingLeg.from_params` of the env's ``walker_params``).
        leg_length: the straight leg's ankle-to-hip length (m).
        knee_limit: the knee actuators' torque limit (N·m).
        knee_hold: torque pressing a straight knee against its stop (N·m, extending).
        knee_frequency: natural frequency (rad/s) of the swing knee's critically damped loop, in acceleration units;
            ``2 ω dt`` = 0.5 at the 10 ms control step keeps the zero-order hold well damped.
        max_flexion: the swing knee's largest target flexion (rad).
        clearance: ankle height (m) the swing knee keeps while its foot is behind the stance foot.
        extend_angle: how far (rad) the swing leg gets ahead of the stance leg before the knee's target is straight.
        straight_tolerance: the swing knee's flexion (rad) below which it counts as straight for the hip's
            retraction torque.
        lean_step: the largest error (rad) of the torso's PD towards a lean target (:meth:`torques`' ``torso_lean``),
            so that it leans over a few control steps: the torso motor's reaction falls on the front thigh, and a
            saturated step towards a lean lifts the lightly loaded front foot of a standing torso walker.
        torso_stiffness, torso_damping: the torso's PD towards upright; the stiffness exceeds the 5 kg torso's
            gravity moment per radian (24.5 N·m/rad), so it stands.
    """

    leg: SwingLeg
    leg_length: float
    knee_limit: float
    knee_hold: float = 10.0
    knee_frequency: float = 25.0
    max_flexion: float = 1.0
    clearance: float = 0.03
    extend_angle: float = 0.3
    straight_tolerance: float = 0.1
    lean_step: float = 0.05
    torso_stiffness: float = 100.0
    torso_damping: float = 22.0

    def __post_init__(self) -> None:
        check_range("knee_hold", self.knee_hold, 0.0, 1e3)
        check_range("knee_frequency", self.knee_frequency, 0.0, 1e3)
        check_range("max_flexion", self.max_flexion, 0.0, 2.6)
        check_range("clearance", self.clearance, 0.0, 0.5)
        check_range("extend_angle", self.extend_angle, 0.0, 1.5, low_open=True)
        check_range("straight_tolerance", self.straight_tolerance, 0.0, 2.6)
        check_range("lean_step", self.lean_step, 0.0, 1.5, low_open=True)

    @classmethod
    def for_walker(cls, walker_params, knee_limit: float, **params) -> "KneeGait":
        return cls(SwingLeg.from_params(walker_params), walker_params.leg_length, knee_limit, **params)

    def torques(self, obs: np.ndarray, leg_torques: np.ndarray, n: int, lift_trailing: bool = False,
                torso_lean: float = 0.0) -> np.ndarray:
        """The actuator torques for one observation from the rule's leg torques ``[hip, stance_ankle,
        trailing_ankle]`` (saturated at their limits): those three, the hip's shrunk where the swing knee could not
        follow it, then the first ``n`` of (stance knee, swing knee, torso). ``lift_trailing``: in double support,
        lift the trailing foot (a heel strike in progress, or the end of a push-off) instead of keeping that leg
        straight. ``torso_lean``: the torso's target pitch (rad, forward > 0; upright by default)."""
        hip = float(leg_torques[0])
        if obs[OBS_DOUBLE] > 0.5 and not lift_trailing:
            swing = -self.knee_hold  # both feet down: straight legs, the push-off's four-bar
        else:
            hip, swing = self.swing_torques(obs, hip)
        torso = self.torso_torque(obs, torso_lean) if n > 2 else 0.0
        stance = self.stance_knee_torque(hip, torso)
        return np.array([hip, leg_torques[1], leg_torques[2], stance, swing, torso][:N_LEG_TORQUES + n])

    def stance_knee_torque(self, hip: float, torso: float) -> float:
        """The stance knee locked straight: the stance thigh carries the reactions of the hip (−hip) and of the
        torso (−torso); the flexing part of them is held by the knee motor, the extending part by the stop."""
        return -self.knee_hold + min(0.0, -hip - torso)

    def torso_torque(self, obs: np.ndarray, lean: float = 0.0) -> float:
        """PD of the torso towards the pitch ``lean``; towards a lean its error is capped at ``lean_step``."""
        error = lean - obs[OBS_TORSO]
        if lean != 0.0:
            error = min(max(error, -self.lean_step), self.lean_step)
        return self.torso_stiffness * error - self.torso_damping * obs[OBS_DTORSO]

    def swing_knee_target(self, obs: np.ndarray) -> float:
        """Behind the stance foot, the flexion that lifts the foot by ``clearance`` where it passes the stance foot
        (a far-back foot would need less, but the leg swings through there fast and the knee must be bent by then);
        ahead of it, the flexion that holds the ankle at a height tapering from ``clearance`` to below the ground."""
        ahead = obs[OBS_TH_ST] - obs[OBS_TH_SW]  # > 0 once the swing foot is ahead of the stance foot
        if ahead <= 0.0:
            return min(self.max_flexion, self.leg.flexion_for_length(self.leg_length - self.clearance))
        return self.flexion_for_ankle_height(obs, self.clearance * (1.0 - ahead / self.extend_angle))

    def flexion_for_ankle_height(self, obs: np.ndarray, height: float) -> float:
        """The swing knee's flexion that holds its ankle ``height`` above the stance ankle at the swing leg's angle
        (at most ``max_flexion``; 0 where even the straight leg does not reach down there)."""
        hip_height = self.leg_length * math.cos(obs[OBS_TH_ST])
        length = (hip_height - height) / max(math.cos(obs[OBS_TH_SW]), 1e-3)
        return min(self.max_flexion, self.leg.flexion_for_length(length))

    def swing_torques(self, obs: np.ndarray, hip: float, target: float | None = None) -> tuple[float, float]:
        """Hip and knee torques of the swing leg: the knee torque that gives the knee its PD acceleration under the
        hip torque ``hip``, and ``hip`` itself unless that knee torque is beyond the knee's limit; then the hip
        torque is shrunk until the knee can follow it (a saturated knee lets the thigh run ahead, and the flexion
        overshoots). ``target``: the
        knee's flexion target, :meth:`swing_knee_target` by default."""
        q, dq = obs[OBS_SWING_KNEE], obs[OBS_DSWING_KNEE]
        target = self.swing_knee_target(obs) if target is None else target
        offset, slope = self.leg.line_offset(q)
        phi = obs[OBS_TH_SW] - offset
        dphi = obs[OBS_DTH_SW] - slope * dq
        w = self.knee_frequency
        accel = w * w * (target - q) - 2.0 * w * dq
        mass, bias = self.leg.dynamics(phi, q, dphi, dq)
        # The thigh's acceleration under the hip torque, given the knee's; then the knee torque that produces both.
        # It is affine in the hip torque: knee = free + share · hip.
        share = mass[1, 0] / mass[0, 0]
        free = mass[1, 1] * accel + bias[1] - share * (bias[0] + mass[0, 1] * accel)
        knee = free + share * hip
        if target <= 0.0 and q < 0.02:
            return hip, min(knee, 0.0) - self.knee_hold  # straight: the stop holds what would extend it further
        if target <= 0.0 and q > self.straight_tolerance and hip * share > 0.0:
            # The knee must straighten before the foot lands, and a hip torque pulling the thigh back (the rule's
            # swing-leg retraction) flexes it: it waits (a bent knee that lands buckles or slips).
            hip, knee = 0.0, free
        if abs(knee) > self.knee_limit:
            bound = math.copysign(self.knee_limit, knee)
            hip = float(np.clip((bound - free) / share, min(0.0, hip), max(0.0, hip)))
            knee = free + share * hip
        return hip, knee

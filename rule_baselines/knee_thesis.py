"""The thesis rule's own adjustments for the MuJoCo knee and torso walkers (the limb law is rule_baselines.limbs).

The thesis' composite rule (rule_baselines.thesis) is written for the straight-legged walker; on the knee and torso
walkers the limb law makes the legs behave straight, the view here gives the rule the knee walker's own stance-foot
reaction, and the extensions here (front foot load, early lift-off, re-step, kick guard; rule_baselines.thesis's
``EXTENSIONS``) adapt rules 1 and 2 where the knee walkers' masses (2 kg feet, 15 kg in all; the torso walker's
5 kg torso) make the straight-legged model's choices fail.
"""

from __future__ import annotations

import numpy as np

from biped_envs.models.params import check_range
from rule_baselines.base import OBS_BETA, OBS_DBETA, OBS_HEEL_RAISED
from rule_baselines.knee_model import KneeSingleSupport
from rule_baselines.limbs import (
    OBS_DOUBLE,
    OBS_DSTANCE_KNEE,
    OBS_DSWING_KNEE,
    OBS_DTH_ST,
    OBS_DTH_SW,
    OBS_DTORSO,
    OBS_STANCE_KNEE,
    OBS_SWING_KNEE,
    OBS_TH_ST,
    OBS_TH_SW,
    OBS_TORSO,
    KneeGait,
)
from rule_baselines.model_view import REST, ModelView
from rule_baselines.push_off import PushOffLaw, ankle_torque_inside_foot, hip_torque_inside_cone, shrink_into


class KneePushOffLaw(PushOffLaw):
    """Rule 1's push-off on the knee and torso walkers, with two extensions of the thesis rule (None: off).

    **Front foot load** (``front_load``, a fraction of the weight): the rear-ankle torque is shrunk until the
    model's front-foot load is at least ``front_load`` of the weight; the light walker's long toe lets the
    saturated rear ankle lift the front foot otherwise. **Early lift-off** (``lift_reserve``, J): the rear foot
    also leaves as soon as the front leg's own rotation carries ``lift_reserve`` more kinetic energy than it needs
    to vault the front foot (``ModelView.stance_vault_margin``), before rule 1's end; from a wide stance the swing
    leg otherwise has too far to go. docs/rules/thesis_extensions.md has the evidence for both.
    """

    def __init__(self, view, ankle_rate: float, rate_gain: float, friction_margin: float,
                 front_load: float | None = None, lift_reserve: float | None = None) -> None:
        super().__init__(view, ankle_rate, rate_gain, friction_margin)
        self.front_load = None if front_load is None else check_range("front_load", front_load, 0.0, 0.5)
        self.lift_reserve = None if lift_reserve is None else check_range("lift_reserve", lift_reserve, 0.0, 1e3)

    def finished(self, obs: np.ndarray) -> bool:
        """Rule 1's end (front leg past the vertical, centre of mass past the front ankle), or a front leg moving
        forward with ``lift_reserve`` to spare over vaulting its foot."""
        if super().finished(obs):
            return True
        return (self.lift_reserve is not None and obs[OBS_DTH_ST] > 0.0
                and self.view.stance_vault_margin() >= self.lift_reserve)

    def rear_ankle_torque(self, obs: np.ndarray, phase: str, hip: float = 0.0, stance_ankle: float = 0.0) -> float:
        torque = super().rear_ankle_torque(obs, phase, hip, stance_ankle)
        if self.front_load is None:
            return torque
        view = self.view
        least = self.front_load * view.params.total_mass * view.params.gravity

        def front_loaded(t: float) -> bool:
            reactions = (view.rest_reactions(hip, stance_ankle, t) if phase == REST
                         else view.push_off_reactions(hip, stance_ankle, t))
            return reactions[1] >= least

        return shrink_into(torque, front_loaded)


class KneeModelView(ModelView):
    """The compass-gait view (rule_baselines.model_view) with the knee walker's own single-support reaction.

    Energies, the centre of mass and the double-support reactions stay those of the lumped compass gait; the stance
    foot's reaction in single support, which bounds the stance ankle's torque (ZMP) and the hip's (friction), is
    the knee walker's (:class:`rule_baselines.knee_model.KneeSingleSupport`) under the knee and torso torques that
    the limb law ``limbs`` will apply with that hip torque.
    """

    def __init__(self, params, walker_params, limbs: KneeGait) -> None:
        super().__init__(params)
        self.body = KneeSingleSupport(walker_params)
        self.limbs = limbs
        self._obs = np.zeros(14)
        self._angles = np.zeros(self.body.n)
        self._rates = np.zeros(self.body.n)

    def load(self, obs: np.ndarray) -> str:
        self._obs[:] = 0.0  # a straight-legged observation (8 entries) is read as straight knees, torso upright
        self._obs[:len(obs)] = obs
        obs = self._obs
        q, dq = obs[OBS_SWING_KNEE], obs[OBS_DSWING_KNEE]
        offset, slope = self.limbs.leg.line_offset(q)
        angles, rates = self._angles, self._rates
        angles[:3] = obs[OBS_TH_ST], obs[OBS_TH_SW] - offset, obs[OBS_TH_SW] - offset + q
        rates[:3] = obs[OBS_DTH_ST], obs[OBS_DTH_SW] - slope * dq, obs[OBS_DTH_SW] - slope * dq + dq
        if self.body.has_torso:
            angles[3], rates[3] = obs[OBS_TORSO], obs[OBS_DTORSO]
        return super().load(obs)

    def single_support_reaction(self, hip: float, stance_ankle: float) -> tuple[float, float]:
        obs = self._obs
        hip, knee = self.limbs.swing_torques(obs, hip)
        knee = float(np.clip(knee, -self.limbs.knee_limit, self.limbs.knee_limit))  # as the actuator applies it
        torso = self.limbs.torso_torque(obs) if self.body.has_torso else 0.0
        forces = self.body.forces(stance_ankle, hip, knee, torso)
        return self.body.reaction(self._angles, self._rates, forces)


#: Stages of the re-step (kept in the rule's memory): none; lifting the front foot; swinging it out; pushing off
#: from the wider stance it landed in.
IDLE, LIFT, SWING, PUSH = 0.0, 1.0, 2.0, 3.0


def mirrored(obs: np.ndarray) -> np.ndarray:
    """``obs`` (both feet down, the front leg labelled stance) as single support on the rear leg: what the env will
    report once the front foot has left the ground."""
    out = np.array(obs, dtype=np.float64)
    out[[OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW]] = obs[[OBS_TH_SW, OBS_TH_ST, OBS_DTH_SW, OBS_DTH_ST]]
    out[[OBS_BETA, OBS_DBETA, OBS_DOUBLE, OBS_HEEL_RAISED]] = 0.0  # no rear-foot pitch, single support, no raised heel
    if len(obs) > OBS_SWING_KNEE:
        knees = [OBS_STANCE_KNEE, OBS_SWING_KNEE, OBS_DSTANCE_KNEE, OBS_DSWING_KNEE]
        out[knees] = obs[[OBS_SWING_KNEE, OBS_STANCE_KNEE, OBS_DSWING_KNEE, OBS_DSTANCE_KNEE]]
    return out


class KneeReStep:
    """The re-step: from a stance too narrow for rule 1, step the front foot out to a wider one and push off there.

    Stages (:meth:`stage`): ``LIFT`` — both feet down, the rear ankle takes the weight and the front knee lifts its
    foot; ``SWING`` — the env now labels the rear leg the stance leg: the hip carries the front foot forward to
    the stance half-angle ``half_angle``, its knee bent for ``clearance`` and straightening over the last ``ramp``
    before the target, while the rear ankle holds the centre of mass as far as its foot allows; ``PUSH`` — both feet
    down again, at least ``landed_fraction`` of the way out: rule 1's push-off from there, with both knees straight,
    even though the walker is moving (the landing is no heel strike to walk on from: the walker has too little
    energy to vault its new front foot), until rule 1 ends and the rule's own lift-off takes over.

    Args:
        view: the rule's :class:`KneeModelView`.
        limbs: the rule's knee gait.
        swing: the rule's hip servo (rule_baselines.push_off.SwingLaw).
        push: the rule's push-off law.
        half_angle: the stance half-angle (rad) the front foot steps out to.
        zmp_margin, friction_margin: the rule's; the rear foot's centre of pressure and reaction stay inside them.
        hold_damping: the rear ankle's damping (N·m·s/rad) of the walker's fall over the rear foot.
        ramp: how far (rad) from its target the stepping foot starts to come down.
        landed_fraction: how far out (of ``half_angle``) the foot must be when it is down again to count as landed
            (nearer in it was set down by a bounce and is lifted again).
    """

    def __init__(self, view: KneeModelView, limbs: KneeGait, swing, push, half_angle: float, zmp_margin: float,
                 friction_margin: float, hold_damping: float = 20.0, ramp: float = 0.08,
                 landed_fraction: float = 0.9) -> None:
        self.view, self.limbs, self.swing, self.push = view, limbs, swing, push
        self.half_angle = check_range("restep_half_angle", half_angle, 0.0, 0.6, low_open=True)
        self.zmp_margin, self.friction_margin = zmp_margin, friction_margin
        self.hold_damping = check_range("hold_damping", hold_damping, 0.0, 1e4)
        self.ramp = check_range("ramp", ramp, 0.0, 1.0, low_open=True)
        self.landed_fraction = check_range("landed_fraction", landed_fraction, 0.0, 1.0)
        p = view.params
        self.weight = p.total_mass * p.gravity

    def stage(self, obs: np.ndarray, stage: float, wanted: bool) -> float:
        """The stage after this observation, from the last one; ``wanted``: a re-step should begin (idle only)."""
        double = obs[OBS_DOUBLE] > 0.5
        if stage == LIFT and not double:
            return SWING
        if stage == SWING and double:
            return PUSH if self.stepped_out(obs) else LIFT  # short of the target it was a bounce: lift it again
        if stage == PUSH and not double:
            # The landing foot bounced off (the rear foot stands alone again: swing on), or the rear foot lifted.
            return SWING if obs[OBS_TH_ST] > obs[OBS_TH_SW] else IDLE
        if stage == PUSH:
            self.view.load(obs)
            return IDLE if self.push.finished(obs) else PUSH
        if stage == IDLE and wanted:
            return LIFT
        return stage

    def stepped_out(self, obs: np.ndarray) -> bool:
        """Both feet down (the front leg labelled stance) at least ``landed_fraction`` of the way out."""
        return obs[OBS_TH_SW] - obs[OBS_TH_ST] >= 2.0 * self.landed_fraction * self.half_angle

    def target(self, obs: np.ndarray) -> float:
        """The stepping leg's angle that puts the feet ``half_angle`` apart (single support on the rear leg)."""
        return obs[OBS_TH_ST] - 2.0 * self.half_angle

    def single_support_leg_torques(self, obs: np.ndarray) -> tuple[float, float]:
        """Hip and rear-ankle torques, ``obs`` read as single support on the rear leg: the hip servoes the front leg
        to its target; the rear ankle holds the centre of mass where it is (its gravity moment and the hip's
        reaction, damped), as far as the rear foot's centre of pressure can go. In a narrow stance the centre of
        mass is near the rear toe, and the stepping foot (2 kg) moving out takes it further: the walker leans
        forward over the rear foot as it steps."""
        view = self.view
        view.load(obs)
        hip = hip_torque_inside_cone(view, self.swing.torque(obs, self.target(obs)), 0.0, self.friction_margin)
        hold = hip - self.weight * view.centre_of_mass_x() - self.hold_damping * obs[OBS_DTH_ST]
        return hip, ankle_torque_inside_foot(view, hip, hold, self.zmp_margin)

    def knee_target(self, obs: np.ndarray) -> float:
        """The stepping knee flexes to carry its foot ``clearance`` above the ground, coming down over the last
        ``ramp`` before the target, where the leg straightens onto the ground."""
        to_go = obs[OBS_TH_SW] - self.target(obs)
        height = self.limbs.clearance * min(1.0, to_go / self.ramp) - 0.01
        return self.limbs.flexion_for_ankle_height(obs, height)

    def leg_torques(self, obs: np.ndarray, stage: float) -> np.ndarray:
        """The rule's leg torques ``[hip, stance ankle, trailing ankle]`` in the env's labels. Lifting (both feet
        down, the front leg still labelled stance): those of the mirrored observation, the hip's sign flipped and
        the rear ankle the trailing one. Pushing: rule 1's rear ankle alone."""
        if stage == PUSH:
            return np.array([0.0, 0.0, self.push.rear_ankle_torque(obs, self.view.load(obs))])
        if stage == LIFT:
            hip, ankle = self.single_support_leg_torques(mirrored(obs))
            return np.array([-hip, 0.0, ankle])
        hip, ankle = self.single_support_leg_torques(obs)
        return np.array([hip, ankle, 0.0])

    def limb_torques(self, obs: np.ndarray, leg_torques: np.ndarray, stage: float, n: int) -> np.ndarray:
        """Every actuator torque for the (saturated) leg torques of :meth:`leg_torques`. Lifting and swinging: the
        rear knee locked straight, the front knee servoed to :meth:`knee_target` under the hip torque (the knee
        gait's swing servo), the torso upright. Pushing: both knees straight, as in the knee gait's double support,
        even where a bounce lifts a foot for a control step."""
        if stage == PUSH:
            down = np.array(obs, dtype=np.float64)
            down[OBS_DOUBLE] = 1.0
            return self.limbs.torques(down, leg_torques, n)
        lifting = stage == LIFT
        single = mirrored(obs) if lifting else obs
        hip = -leg_torques[0] if lifting else leg_torques[0]
        hip, front_knee = self.limbs.swing_torques(single, hip, self.knee_target(single))
        torso = self.limbs.torso_torque(single) if n > 2 else 0.0
        rear_knee = self.limbs.stance_knee_torque(hip, torso)
        if lifting:
            return np.array([-hip, leg_torques[1], leg_torques[2], front_knee, rear_knee, torso][:3 + n])
        return np.array([hip, leg_torques[1], leg_torques[2], rear_knee, front_knee, torso][:3 + n])


class KneeKickGuard:
    """The kick guard: the hip's bound while the swing knee is kicked into flexion right after a foot leaves.

    A foot leaves the ground pitched heel-up after a push-off from a wide stance, and the walker's levelling servo
    snaps it level; its reaction on the shank, which the knee gait's swing-leg model (a level foot) does not have,
    kicks the swing knee into flexion, and braking that unloads the stance foot far below what the model predicts,
    while the saturated hip's reaction pushes it back: it slips. While the swing foot is behind the stance foot
    and its knee flexes faster than ``rate`` (rad/s) the hip torque is held within ``limit`` (N·m), which keeps
    its reaction (about ``limit`` / leg length) inside the cone of a foot loaded that little.
    docs/rules/thesis_extensions.md has the traces and the numbers.

    Args:
        limit: the hip torque's bound (N·m) during the kick.
        rate: the swing knee's flexion rate (rad/s) above which it counts as kicked.
    """

    def __init__(self, limit: float, rate: float = 3.0) -> None:
        self.limit = check_range("kick_hip_limit", limit, 0.0, 1e3)
        self.rate = check_range("kick_rate", rate, 0.0, 1e3)

    def kicked(self, obs: np.ndarray) -> bool:
        """Single support, the swing foot behind the stance foot, its knee flexing faster than ``rate``."""
        return (obs[OBS_DOUBLE] < 0.5 and len(obs) > OBS_DSWING_KNEE and obs[OBS_TH_SW] > obs[OBS_TH_ST]
                and obs[OBS_DSWING_KNEE] > self.rate)

    def hip_torque(self, obs: np.ndarray, hip: float) -> float:
        return float(np.clip(hip, -self.limit, self.limit)) if self.kicked(obs) else hip

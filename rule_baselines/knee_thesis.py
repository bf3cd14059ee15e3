"""The thesis rule's own adjustments for the MuJoCo knee and torso walkers (the limb law is rule_baselines.limbs).

The thesis' composite rule (rule_baselines.thesis) is written for the straight-legged walker; on the knee and torso
walkers the limb law makes the legs behave straight, and the pieces here adapt rule 1 and 2 where the knee walkers'
masses (2 kg feet, 15 kg in all; the torso walker's 5 kg torso) make the straight-legged model's choices fail.
"""

from __future__ import annotations

import numpy as np

from biped_envs.models.params import check_range
from rule_baselines.knee_model import KneeSingleSupport
from rule_baselines.limbs import (
    OBS_DSWING_KNEE,
    OBS_DTH_ST,
    OBS_DTH_SW,
    OBS_DTORSO,
    OBS_SWING_KNEE,
    OBS_TH_ST,
    OBS_TH_SW,
    OBS_TORSO,
    KneeGait,
)
from rule_baselines.model_view import REST, ModelView
from rule_baselines.push_off import PushOffLaw, shrink_into


class KneePushOffLaw(PushOffLaw):
    """Rule 1's push-off for the knee walkers, which also keeps the front foot loaded.

    The knee walkers are light (15 kg, against the footed walker's 20 kg) and their toe is long (0.20 m): the
    push-off's rate servo saturates the rear ankle at 30 N·m, where the model leaves the front foot 7 N (5 % of
    the weight) and MuJoCo's soft contact lets it float off (per-step trace of KneeWalkerStart seed 100: the
    stance leg handed back and forth between the feet every control step). The rear-ankle torque is shrunk until
    the model's front-foot load is at least ``front_load`` of the weight.

    **Early lift-off** (``lift_reserve``, J; None: the thesis' end of the push-off only): the rear foot also leaves
    as soon as the front leg's own rotation carries ``lift_reserve`` more kinetic energy than it needs to vault the
    front foot (``ModelView.stance_vault_margin``). Rule 1 as written pushes until the front leg is past the
    vertical; from a wide start stance the rear leg is then 0.6 rad behind (KneeWalkerStart seed 104, half-angle
    0.30), and the swing leg, with the hip saturated at 30 N·m, either overshoots its target (to −0.72 rad) and
    lands on a 0.45 rad step after swinging back, or lands with its knee still bent: the impact of that long step
    leaves too little energy to vault the next stance foot (0.63 rad/s post-impact at −0.38 rad), or the bent new
    stance knee buckles. Lifting off earlier (front leg near −0.12 rad) leaves a shorter swing and more stance
    travel for it. Success on KneeWalkerStart seeds 100–149: 0.10 without, 0.50 / 0.66 / 0.64 / 0.62 / 0.56 /
    0.28 at 0.5 / 0.75 / 1 / 1.25 / 1.5 / 2 J; TorsoWalkerStart 0.00 → 0.52 at 1 J.
    """

    def __init__(self, view, ankle_rate: float, rate_gain: float, friction_margin: float,
                 front_load: float = 0.15, lift_reserve: float | None = 1.0) -> None:
        super().__init__(view, ankle_rate, rate_gain, friction_margin)
        self.front_load = check_range("front_load", front_load, 0.0, 0.5)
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

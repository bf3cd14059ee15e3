"""Rule ``thesis``: the composite controller of ch. 7.1.1 — the guidelines plus rules 1 and 2 as one state machine.

Phases, read from the observation alone:
- **standing / push-off** (both feet down): rule 1 — push off with the rear ankle at a constant angular velocity,
  friction-limited, until the front leg has crossed the vertical and the centre of mass has passed the front ankle
  (guideline: the rear foot behind the centre of mass, support then shifts to the front leg). In a stance
  narrower than the toe the onset of a push-off would lift the front foot instead; there the front ankle shifts
  the weight onto the front foot (guideline 4) and the rear leg lifts at once.
- **lift-off**: the rear toe is lifted (the dorsiflexing torque that unloads it, from the model) and the hip
  starts the swing (rule 2), its torque shrunk until the front foot's reaction is inside its friction cone.
- **single support**: rule 2 — the hip servoes the swing leg quickly to −``step_angle`` so that it lands before the
  hip falls (to +``step_angle``, behind, when the walker can no longer vault its stance foot and rolls back); the
  stance ankle regulates the walker's mechanical energy towards ``target_energy`` (pushing while it is short of
  it, damping the fall while above it: the damper of rule 2), always inside the foot's ZMP limits.
- **stopped** (a full stop or a backward fall ends on two flat feet): back to rule 1 — the walker restarts.

The energy target defaults to the post-impact energy of the 4° virtual-slope gait of ch. 4.2.1, a gait the walker
is known to sustain. Torques change only through the state, so they stay continuous within each phase (guideline 6).
"""

from __future__ import annotations

import numpy as np

from biped_envs.models.params import check_range
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE
from rule_baselines.base import OBS_DTH_ST, OBS_DTH_SW, OBS_TH_ST, OBS_TH_SW, RulePolicy
from rule_baselines.model_view import PUSH_OFF, REST, SINGLE, ModelView
from rule_baselines.push_off import (
    PushOffLaw,
    SwingLaw,
    ankle_torque_inside_foot,
    hip_torque_inside_cone,
    toe_lift_torque,
    weight_shift_torque,
)


class ThesisPolicy(RulePolicy):
    name = "thesis"

    def __init__(self, env, step_angle: float = 0.25, hip_stiffness: float = 150.0, hip_damping: float = 15.0,
                 energy_gain: float = 20.0, target_energy: float | None = None, ankle_rate: float = 1.0,
                 rate_gain: float = 40.0, friction_margin: float = 0.9, zmp_margin: float = 0.8) -> None:
        super().__init__(env)
        self.view = ModelView(self.params)
        self.push = PushOffLaw(self.view, ankle_rate, rate_gain, friction_margin)
        self.swing = SwingLaw(step_angle, hip_stiffness, hip_damping)
        self.energy_gain = check_range("energy_gain", energy_gain, 0.0, 1e4)
        self.zmp_margin = check_range("zmp_margin", zmp_margin, 0.0, 1.0, low_open=True)
        if target_energy is None:
            target_energy = self._energy_of(THESIS_VIRTUAL_SLOPE_STATE)
        self.target_energy = check_range("target_energy", target_energy, 0.0, 1e6)

    def _energy_of(self, gait_state) -> float:
        obs = np.zeros(8)
        obs[[OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW]] = gait_state
        self.view.load(obs)
        return self.view.energy()

    def swing_target(self, obs: np.ndarray) -> float:
        """Rule 2 puts the swing foot where the walker is falling: ahead, unless it cannot vault its stance foot
        any more and rolls back — then behind, so that it lands on both feet and restarts (our extension)."""
        rolling_back = obs[OBS_TH_ST] < 0.0 and self.view.energy() < self.view.vault_energy()
        return self.swing.step_angle if rolling_back else -self.swing.step_angle

    def swing_hip_torque(self, obs: np.ndarray) -> float:
        return self.swing.torque(obs, self.swing_target(obs))

    def torques(self, obs: np.ndarray) -> np.ndarray:
        phase = self.view.load(obs)
        if phase == SINGLE:
            wanted = self.energy_gain * (self.target_energy - self.view.energy())
            hip = hip_torque_inside_cone(self.view, self.swing_hip_torque(obs), 0.0, self.push.friction_margin)
            ankle = ankle_torque_inside_foot(self.view, hip, wanted, self.zmp_margin)
            return np.array([hip, ankle, 0.0])
        if self.push.finished(obs):  # the toe lifts in this step: from now on the front foot carries everything
            hip = hip_torque_inside_cone(self.view, self.swing_hip_torque(obs), 0.0, self.push.friction_margin)
            lift = toe_lift_torque(self.view, hip, 0.0) if phase == PUSH_OFF else 0.0
            return np.array([hip, 0.0, lift])
        if phase == REST and self.push.lifts_front_foot():
            return np.array([0.0, weight_shift_torque(self.view), 0.0])
        return np.array([0.0, 0.0, self.push.rear_ankle_torque(obs, phase)])


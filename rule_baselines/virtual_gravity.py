"""Rule ``virtual_gravity``: level-ground walking as walking down a virtual slope φ (thesis ch. 3.6).

Asano and Yamakita's virtual gravity: on level ground the walker obeys M q̈ + c + G_0(q) = Q(u), on a slope φ it
obeys M q̈ + c + G_φ(q) = 0. Choosing the torques so that Q(u) = G_0(q) − G_φ(q) makes the two identical, and the
heel strike does not involve gravity, so the level walker follows the passive gait of the slope φ exactly. With
Q = [τ_ankle − τ_hip, τ_hip] (docs/conventions.md) and G_γ = [−(mH L + m a + m L) g sin(θ1 + γ), m b g sin(θ2 + γ)]:

    τ_hip   = m b g (sin(θ2 + γ) − sin(θ2 + φ))
    τ_ankle = (mH L + m a + m L) g (sin(θ1 + φ) − sin(θ1 + γ)) + τ_hip

on ground of slope γ (γ = 0 on level ground).

``formulation`` chooses the virtual field. ``"slope"``: gravity turned by φ − γ, its magnitude kept, as above.
``"asano"``: Asano and Yamakita's virtual gravity, a field along the ground added to the real one, so that the
total makes the angle φ with the normal and has the magnitude g cos γ / cos φ: G_φ above is scaled by
cos γ / cos φ. The gait is the slope's with time scaled by √(cos φ / cos γ); at φ = 4° on level ground its
rates are 1.0012 times the passive slope's, the thesis' printed initial condition (ch. 4.2.1, docs/thesis/).

In double support it applies no torque (it is a walking law, not a starting rule).
"""

from __future__ import annotations

import math

import numpy as np

from biped_envs.models.params import check_range
from rule_baselines.base import OBS_DOUBLE, OBS_TH_ST, OBS_TH_SW, RulePolicy

#: The virtual fields of ``formulation`` (module docstring).
FORMULATIONS = ("slope", "asano")


class VirtualGravityPolicy(RulePolicy):
    name = "virtual_gravity"

    def __init__(self, env, slope: float = math.radians(4.0), formulation: str = "slope") -> None:
        super().__init__(env)
        self.slope = check_range("slope", slope, -math.pi / 6, math.pi / 6)
        if formulation not in FORMULATIONS:
            raise ValueError(f"formulation must be one of {FORMULATIONS}, got {formulation!r}")
        self.formulation = formulation
        p = self.params
        b = p.leg_length - p.leg_com
        self._stance_gain = (p.hip_mass * p.leg_length + p.leg_mass * p.leg_com + p.leg_mass * p.leg_length) * \
            p.gravity
        self._swing_gain = p.leg_mass * b * p.gravity
        # On a real slope γ the law supplies only the difference between G_γ and G_φ (scaled for Asano's field).
        self._ground = p.slope
        self._field = math.cos(p.slope) / math.cos(self.slope) if formulation == "asano" else 1.0

    def torques(self, obs: np.ndarray) -> np.ndarray:
        if obs[OBS_DOUBLE] > 0.5:
            return np.zeros(3)
        th1, th2 = obs[OBS_TH_ST], obs[OBS_TH_SW]
        hip = self._swing_gain * (math.sin(th2 + self._ground) - self._field * math.sin(th2 + self.slope))
        ankle = self._stance_gain * (self._field * math.sin(th1 + self.slope) - math.sin(th1 + self._ground)) + hip
        return np.array([hip, ankle, 0.0])

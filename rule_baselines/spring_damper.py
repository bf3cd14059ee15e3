"""Rule ``spring_damper``: torsional springs and dampers at the hip and the stance ankle (thesis ch. 3.7).

Thesis eq. 3.18–3.19 put a spring Ka and damper Ca at the stance ankle and a spring Kh (rest angle P) and damper
Ch between the legs. As printed they are not a spring-damper pair — the rest angle P and the damper enter the two
legs' equations with the same sign instead of opposite ones — so the law here is the physical element those
equations describe, its reaction acting on the stance leg through the hip (docs/conventions.md):

    τ_hip   = −Kh (θ_sw − θ_st + P) − Ch (θ̇_sw − θ̇_st)     (on the swing leg; P > 0 puts its rest ahead)
    τ_ankle = −Ka θ_st − Ca θ̇_st                          (on the stance leg, from its foot)

The hip spring's rest angle follows the roles of the legs, so at each leg swap it is re-tensioned: that is the
energy the walker gets. Damping defaults to critical: Ca = 2 √(Ka I_ankle) with I_ankle the walker's inertia about
the stance ankle, Ch = 2 √(Kh I_hip) with I_hip the swing leg's about the hip. No torque in double support.
"""

from __future__ import annotations

import math

import numpy as np

from biped_envs.models.params import check_range
from rule_baselines.base import OBS_DOUBLE, OBS_DTH_ST, OBS_DTH_SW, OBS_TH_ST, OBS_TH_SW, RulePolicy


class SpringDamperPolicy(RulePolicy):
    name = "spring_damper"

    def __init__(self, env, ankle_stiffness: float = 7500.0, hip_stiffness: float = 5000.0,
                 hip_rest_angle: float = 0.6, ankle_damping: float | None = None,
                 hip_damping: float | None = None) -> None:
        super().__init__(env)
        p = self.params
        b = p.leg_length - p.leg_com
        ankle_inertia = p.hip_mass * p.leg_length**2 + p.leg_mass * p.leg_com**2 + p.leg_mass * p.leg_length**2
        hip_inertia = p.leg_mass * b * b
        self.ankle_stiffness = check_range("ankle_stiffness", ankle_stiffness, 0.0, 1e7)
        self.hip_stiffness = check_range("hip_stiffness", hip_stiffness, 0.0, 1e7)
        self.hip_rest_angle = check_range("hip_rest_angle", hip_rest_angle, -math.pi / 2, math.pi / 2)
        critical_ankle = 2.0 * math.sqrt(self.ankle_stiffness * ankle_inertia)
        critical_hip = 2.0 * math.sqrt(self.hip_stiffness * hip_inertia)
        self.ankle_damping = check_range("ankle_damping", critical_ankle if ankle_damping is None
                                         else ankle_damping, 0.0, 1e7)
        self.hip_damping = check_range("hip_damping", critical_hip if hip_damping is None else hip_damping,
                                       0.0, 1e7)

    def torques(self, obs: np.ndarray) -> np.ndarray:
        if obs[OBS_DOUBLE] > 0.5:
            return np.zeros(3)
        th1, th2, dth1, dth2 = obs[OBS_TH_ST], obs[OBS_TH_SW], obs[OBS_DTH_ST], obs[OBS_DTH_SW]
        hip = -self.hip_stiffness * (th2 - th1 + self.hip_rest_angle) - self.hip_damping * (dth2 - dth1)
        ankle = -self.ankle_stiffness * th1 - self.ankle_damping * dth1
        return np.array([hip, ankle, 0.0])

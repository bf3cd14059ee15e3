"""What a rule may know of the walker: the model's kernels evaluated at the state read from the observation.

The rules are built from the env, so they know its parameters (as the thesis' rules assume a known model); at run
time they see only the observation. From the observation's angles, rates and phase flags this module rebuilds the
kernel state — the rear toe's position follows from the rear foot pitch — and asks the model for the centre of mass
and the ground reactions a candidate torque would produce, so that a rule can keep its contacts inside their
friction cones and its centre of pressure inside its feet.
"""

from __future__ import annotations

import math

import numpy as np

from biped_envs.models.compass_gait import (
    BETA,
    DBETA,
    DTH_ST,
    DTH_SW,
    N_INPUT,
    N_STATE,
    TH_ST,
    TH_SW,
    TOE_X,
    U_HIP,
    U_STANCE_ANKLE,
    U_TRAILING_ANKLE,
    centre_of_mass_x,
    kinetic_energy,
    potential_energy,
    push_off_reactions,
    rest_reactions,
    single_support_reaction,
)
from biped_envs.models.params import CompassGaitParams
from biped_envs.models.systems import TOE_SLIP_MIN_LOAD
from rule_baselines.base import (
    OBS_BETA,
    OBS_DBETA,
    OBS_DOUBLE,
    OBS_DTH_ST,
    OBS_DTH_SW,
    OBS_HEEL_RAISED,
    OBS_TH_ST,
    OBS_TH_SW,
)

SINGLE, PUSH_OFF, REST = "single", "push_off", "rest"


def affine_root(f, target: float = 0.0) -> float:
    """The torque τ with f(τ) = target, for an f affine in τ — the kernels' reactions are linear in the torques,
    so two evaluations solve it. NaN if f does not depend on τ."""
    f0, f1 = f(0.0), f(1.0)
    return (target - f0) / (f1 - f0) if f1 != f0 else math.nan


class ModelView:
    """The walker model seen through one observation."""

    def __init__(self, params: CompassGaitParams) -> None:
        self.params = params
        self._p = params.as_array()
        self._x = np.zeros(N_STATE)
        self._u = np.zeros(N_INPUT)

    def load(self, obs: np.ndarray) -> str:
        """Rebuild the kernel state from ``obs``; returns the phase."""
        x, p = self._x, self.params
        x[:] = 0.0
        x[TH_ST], x[TH_SW] = obs[OBS_TH_ST], obs[OBS_TH_SW]
        x[DTH_ST], x[DTH_SW] = obs[OBS_DTH_ST], obs[OBS_DTH_SW]
        x[BETA], x[DBETA] = obs[OBS_BETA], obs[OBS_DBETA]
        rear_ankle_x = p.leg_length * (math.sin(x[TH_ST]) - math.sin(x[TH_SW]))
        x[TOE_X] = rear_ankle_x + p.toe_length * math.cos(x[BETA])
        if obs[OBS_HEEL_RAISED] > 0.5:
            return PUSH_OFF
        return REST if obs[OBS_DOUBLE] > 0.5 else SINGLE

    def _inputs(self, hip: float, stance_ankle: float, trailing_ankle: float) -> np.ndarray:
        self._u[:] = 0.0
        self._u[U_HIP], self._u[U_STANCE_ANKLE], self._u[U_TRAILING_ANKLE] = hip, stance_ankle, trailing_ankle
        return self._u

    def centre_of_mass_x(self) -> float:
        """Centre of mass along the ground, relative to the stance (front) ankle."""
        return centre_of_mass_x(self._x[TH_ST], self._x[TH_SW], self._p)

    def energy(self) -> float:
        x = self._x
        return (kinetic_energy(x[TH_ST], x[TH_SW], x[DTH_ST], x[DTH_SW], self._p)
                + potential_energy(x[TH_ST], x[TH_SW], self._p))

    def vault_energy(self) -> float:
        """Mechanical energy the walker needs to carry its hip over the stance foot (stance leg vertical, swing leg
        where it is now)."""
        return potential_energy(0.0, self._x[TH_SW], self._p)

    def stance_vault_margin(self) -> float:
        """Kinetic energy of the stance leg's rotation (the swing leg at rest) less the potential energy it needs
        to carry the hip over the stance foot: negative when the stance leg alone would not vault."""
        x = self._x
        return (kinetic_energy(x[TH_ST], x[TH_SW], x[DTH_ST], 0.0, self._p)
                + potential_energy(x[TH_ST], x[TH_SW], self._p) - potential_energy(0.0, x[TH_SW], self._p))

    def single_support_reaction(self, hip: float, stance_ankle: float) -> tuple[float, float]:
        return single_support_reaction(self._x, self._inputs(hip, stance_ankle, 0.0), self._p)

    def push_off_reactions(self, hip: float, stance_ankle: float, trailing_ankle: float):
        return push_off_reactions(self._x, self._inputs(hip, stance_ankle, trailing_ankle), self._p)

    def rest_reactions(self, hip: float, stance_ankle: float, trailing_ankle: float):
        return rest_reactions(self._x, self._inputs(hip, stance_ankle, trailing_ankle), self._p)

    def push_off_onset_torque(self, stance_ankle: float = 0.0) -> float:
        """Trailing-ankle torque that brings the rear centre of pressure to the toe when standing (negative), with
        the front ankle's torque ``stance_ankle``."""
        toe = self.params.toe_length

        return affine_root(lambda torque: -torque - toe * self.rest_reactions(0.0, stance_ankle, torque)[3])

    def heel_assist_torque(self, margin: float) -> float:
        """Standing: the front-ankle torque that puts the front centre of pressure ``margin`` of the way to its
        heel together with the rear one at the toe. It moves load from the rear foot to the front one
        (``(N_front − N_rear) d = τ_front + τ_rear`` at rest, ``2d`` the stance width), which lowers the push-off's
        onset torque. The statics are linear in both torques: a 2×2 solve."""
        heel, toe = margin * self.params.ankle_from_heel, self.params.toe_length
        base = np.array(self.rest_reactions(0.0, 0.0, 0.0))
        d_front = np.array(self.rest_reactions(0.0, 1.0, 0.0)) - base
        d_rear = np.array(self.rest_reactions(0.0, 0.0, 1.0)) - base
        # rear CoP at the toe: -τ_r = toe N_r;  front CoP at the heel: τ_f = heel N_f
        a = np.array([[-toe * d_front[3], -1.0 - toe * d_rear[3]], [1.0 - heel * d_front[1], -heel * d_rear[1]]])
        front, _ = np.linalg.solve(a, [toe * base[3], heel * base[1]])
        return max(0.0, float(front))

    def inside_friction_cones(self, reactions, margin: float = 0.9) -> bool:
        """Every loaded contact of ``(F_front_x, F_front_y, F_rear_x, F_rear_y)`` inside ``margin`` × its cone."""
        mu = margin * self.params.friction
        ffx, ffy, rfx, rfy = reactions
        # As in the model's slip guard, an unloading toe is not judged (biped_envs.models.systems).
        rear_judged = rfy > TOE_SLIP_MIN_LOAD * self.params.total_mass * self.params.gravity
        return abs(ffx) <= mu * ffy and (not rear_judged or abs(rfx) <= mu * rfy)

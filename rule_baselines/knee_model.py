"""Single support of the MuJoCo knee and torso walkers as a planar point-mass chain, for the ground reaction.

The compass-gait model the rules read (``env.unwrapped.params``) lumps each knee-walker leg into one straight rod
and the torso into the hip. In single support that misses what the swing knee does: right after a push-off from a
wide stance the swing knee flexes fast and the stance foot carries far less than the lumped model predicts, so a
stance-ankle torque bounded by the lumped model tips the foot over its toe (docs/rules/knee_gait.md).

This model has the knee walker's own masses (``biped_envs.mujoco.KneeParams``: point masses mid-thigh and mid-shank,
the hip, the torso's mass; the swing foot as a point at its ankle, held level by the walker's servo, with the couple
of its off-ankle weight on the shank) on a stance leg locked straight, a swing thigh and shank, and a torso. With
absolute link pitches ``x = (θ_st, φ_thigh, φ_shank[, ψ_torso])`` (project convention: forward pitch > 0) every point
mass sits at ``Σ a_k u(x_k)`` with ``u(θ) = (sin θ, cos θ)``, so its Jacobian and velocity-product acceleration are
sums over the links; ``M ẍ + b = Q``, and the ground's force on the walker is the masses' ``Σ m (a − g)`` plus the
stance foot's weight.
"""

from __future__ import annotations

import math

import numpy as np

GRAVITY = 9.81
#: Coordinates: stance leg, swing thigh, swing shank, torso.
STANCE, THIGH, SHANK, TORSO = range(4)


class KneeSingleSupport:
    """The knee (or torso) walker in single support: its ground reaction for given joint torques.

    Args:
        p: a ``biped_envs.mujoco.KneeParams`` or ``TorsoParams``.
    """

    def __init__(self, p) -> None:
        lt, ls, leg = p.thigh_length, p.knee_height, p.leg_length
        self.has_torso = hasattr(p, "torso_mass")
        self.n = 4 if self.has_torso else 3
        # (mass, [(coordinate, coefficient of u(x_coordinate))]) for every moving point mass
        masses = [
            (p.shank_mass, [(STANCE, 0.5 * ls)]),
            (p.thigh_mass, [(STANCE, ls + 0.5 * lt)]),
            (p.hip_mass, [(STANCE, leg)]),
            (p.thigh_mass, [(STANCE, leg), (THIGH, -0.5 * lt)]),
            (p.shank_mass, [(STANCE, leg), (THIGH, -lt), (SHANK, -0.5 * ls)]),
            (p.foot_mass, [(STANCE, leg), (THIGH, -lt), (SHANK, -ls)]),
        ]
        if self.has_torso:
            masses.append((p.torso_mass, [(STANCE, leg), (TORSO, p.torso_length)]))
        self._masses = masses
        self.total_mass = p.total_mass
        self._stance_foot_weight = p.foot_mass * GRAVITY
        self.foot_couple = p.foot_mass * GRAVITY * (0.5 * p.foot_length - p.ankle_from_heel)

    def reaction(self, angles: np.ndarray, rates: np.ndarray, generalised_forces: np.ndarray) -> tuple[float, float]:
        """Ground force ``(F_x, F_y)`` on the stance foot for link pitches ``angles``, their ``rates`` and the
        joint torques' generalised forces (:meth:`forces`)."""
        n = self.n
        mass = np.zeros((n, n))
        rhs = np.array(generalised_forces, dtype=np.float64)
        jacobians, biases = [], []
        for m, links in self._masses:
            jac = np.zeros((2, n))
            bias = np.zeros(2)
            for k, a in links:
                s, c = math.sin(angles[k]), math.cos(angles[k])
                jac[:, k] += (a * c, -a * s)
                bias -= (a * s * rates[k] ** 2, a * c * rates[k] ** 2)
            mass += m * jac.T @ jac
            rhs -= m * jac.T @ (bias + (0.0, GRAVITY))
            jacobians.append(jac)
            biases.append(bias)
        accel = np.linalg.solve(mass, rhs)
        force = np.zeros(2)
        for (m, _), jac, bias in zip(self._masses, jacobians, biases):
            force += m * (jac @ accel + bias + (0.0, GRAVITY))
        return float(force[0]), float(force[1] + self._stance_foot_weight)

    def forces(self, stance_ankle: float, hip: float, knee: float, torso: float = 0.0) -> np.ndarray:
        """Generalised forces of the joint torques (each on its child link, its reaction on the parent) and of the
        swing foot's couple on the shank."""
        q = np.zeros(self.n)
        q[STANCE] += stance_ankle - hip
        q[THIGH] += hip - knee
        q[SHANK] += knee + self.foot_couple
        if self.has_torso:
            q[TORSO] += torso
            q[STANCE] -= torso  # the torso motor's reaction falls on the stance thigh
        return q

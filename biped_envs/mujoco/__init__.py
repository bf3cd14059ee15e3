"""MuJoCo physics of the biped-envs walkers: the models (``models``) and the adapter the envs use (``walker``).

Planar MJCF twins of the analytic walkers (compass, footed) and the thesis' knee and torso walkers, in the
slope frame and angle, torque and ``info`` conventions of docs/conventions.md.
"""

from biped_envs.mujoco.models import (
    CompassParams,
    FootedParams,
    KneeParams,
    TorsoParams,
    WalkerParams,
    build_model,
    make_params,
)
from biped_envs.mujoco.walker import FootContact, MujocoWalker

__all__ = [
    "CompassParams",
    "FootContact",
    "FootedParams",
    "KneeParams",
    "MujocoWalker",
    "TorsoParams",
    "WalkerParams",
    "build_model",
    "make_params",
]

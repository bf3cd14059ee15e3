"""Gymnasium adapters: walkers combined with tasks."""

from biped_envs.envs.compass_gait import CompassGaitEnv

__all__ = ["CompassGaitEnv"]

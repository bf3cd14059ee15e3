"""Registers every environment of the suite under the ``biped_envs`` namespace (called on import)."""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from biped_envs.envs.mujoco_ids import register_mujoco_envs

ANALYTIC_TASKS = {
    "Passive": 1000,
    "Walk": 1000,
    "Start": 1000,
    "Recover": 2000,
}


def register_envs() -> None:
    for task, max_steps in ANALYTIC_TASKS.items():
        env_id = f"biped_envs/CompassGait{task}-v0"
        if env_id in registry:
            continue
        register(
            id=env_id,
            entry_point="biped_envs.envs.compass_gait:CompassGaitEnv",
            # gym.make_vec(env_id, num_envs=n) builds the batched env: one kernel steps all n walkers.
            vector_entry_point="biped_envs.vector:CompassGaitVectorEnv",
            kwargs={"task": task},
            max_episode_steps=max_steps,
        )
    register_mujoco_envs()

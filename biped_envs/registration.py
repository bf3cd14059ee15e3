"""Registers every environment of the suite under the ``biped_envs`` namespace (called on import), in every version
(``biped_envs.envs.mujoco_ids.VERSION_KWARGS``)."""

from __future__ import annotations

from biped_envs.envs.mujoco_ids import register_mujoco_envs, register_versions

#: What each version changes in the analytic walker itself, beside the tasks' version kwargs: nothing yet (the
#: sliding and rolling feet, ``foot_contact="slide_and_roll"``, are opt-in until they cover all of double support).
ANALYTIC_VERSION_KWARGS: dict[int, dict] = {}
ANALYTIC_TASKS = {
    "Passive": 1000,
    "Walk": 1000,
    "Start": 1000,
    "Recover": 2000,
}


def register_envs() -> None:
    for task, max_steps in ANALYTIC_TASKS.items():
        # gym.make_vec(env_id, num_envs=n) builds the batched env: one kernel steps all n walkers.
        register_versions(f"biped_envs/CompassGait{task}-v0", "biped_envs.envs.compass_gait:CompassGaitEnv",
                          {"task": task}, max_steps, ANALYTIC_VERSION_KWARGS,
                          vector_entry_point="biped_envs.vector:CompassGaitVectorEnv")
    register_mujoco_envs()

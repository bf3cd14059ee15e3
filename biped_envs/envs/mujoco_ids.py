"""The registered MuJoCo walker environments: one table of IDs, and the function that registers them.

IDs are ``biped_envs/<Walker><Task>-v0`` (shared/DESIGN.md), every one a ``MujocoWalkerEnv``; the episode lengths
are those of the analytic envs (10 s at the 0.01 s control step, 20 s for Recover). There is no
``CompassWalkerStart``: standing still on two point feet cannot start a gait. Only the compass twin walks
passively down the 3° slope (the thesis' ch. 3.5 walker).
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

ENTRY_POINT = "biped_envs.envs.mujoco_walker:MujocoWalkerEnv"

_EPISODE_STEPS = {"Passive": 1000, "Walk": 1000, "Start": 1000, "Recover": 2000}
_WALKER_TASKS = {
    "Compass": ("compass", ("Passive", "Walk", "Recover")),
    "Footed": ("footed", ("Walk", "Start", "Recover")),
    "Knee": ("knee", ("Walk", "Start", "Recover")),
    "Torso": ("torso", ("Walk", "Start", "Recover")),
}

#: ID → ``{"kwargs": ..., "max_episode_steps": ...}`` of every MuJoCo walker env.
MUJOCO_ENVS: dict[str, dict] = {
    f"biped_envs/{name}Walker{task}-v0": {
        "kwargs": {"walker": walker, "task": task},
        "max_episode_steps": _EPISODE_STEPS[task],
    }
    for name, (walker, tasks) in _WALKER_TASKS.items()
    for task in tasks
}


def register_mujoco_envs() -> None:
    """Register every ID of ``MUJOCO_ENVS`` with Gymnasium (those already registered are left as they are)."""
    for env_id, spec in MUJOCO_ENVS.items():
        if env_id in registry:
            continue
        register(id=env_id, entry_point=ENTRY_POINT, kwargs=dict(spec["kwargs"]),
                 max_episode_steps=spec["max_episode_steps"])

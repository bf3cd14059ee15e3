"""The registered MuJoCo walker environments: one table of IDs, the env versions, and the function that registers them.

IDs are ``biped_envs/<Walker><Task>-v<version>`` (shared/DESIGN.md), every one a ``MujocoWalkerEnv``; the episode
lengths are those of the analytic envs (10 s at the 0.01 s control step, 20 s for Recover). There is no
``CompassWalkerStart``: standing still on two point feet cannot start a gait. Only the compass twin walks
passively down the 3° slope (the thesis' ch. 3.5 walker). Every ID exists in every version of ``VERSION_KWARGS``.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

ENTRY_POINT = "biped_envs.envs.mujoco_walker:MujocoWalkerEnv"
#: ``gym.make_vec(env_id, num_envs=n)`` builds the batched env: the n walkers stepped in one call.
VECTOR_ENTRY_POINT = "biped_envs.mujoco_vector:MujocoWalkerVectorEnv"

#: Env version → the kwargs its registrations add to every ID's (the analytic IDs' too, biped_envs.registration).
#: v1: the tasks' ``reward_version`` 1, rewards that pay walking and not standing (biped_envs.tasks).
VERSION_KWARGS: dict[int, dict] = {0: {}, 1: {"reward_version": 1}}

_EPISODE_STEPS = {"Passive": 1000, "Walk": 1000, "Start": 1000, "Recover": 2000}
_WALKER_TASKS = {
    "Compass": ("compass", ("Passive", "Walk", "Recover")),
    "Footed": ("footed", ("Walk", "Start", "Recover")),
    "Knee": ("knee", ("Walk", "Start", "Recover")),
    "Torso": ("torso", ("Walk", "Start", "Recover")),
}

#: ID (``-v0``) → ``{"kwargs": ..., "max_episode_steps": ...}`` of every MuJoCo walker env.
MUJOCO_ENVS: dict[str, dict] = {
    f"biped_envs/{name}Walker{task}-v0": {
        "kwargs": {"walker": walker, "task": task},
        "max_episode_steps": _EPISODE_STEPS[task],
    }
    for name, (walker, tasks) in _WALKER_TASKS.items()
    for task in tasks
}


def versioned_id(env_id: str, version: int) -> str:
    """The ``-v0`` ID ``env_id`` at ``version``: ``versioned_id("biped_envs/FootedWalkerStart-v0", 1)`` is
    ``"biped_envs/FootedWalkerStart-v1"``."""
    if not env_id.endswith("-v0"):
        raise ValueError(f"env_id must be a -v0 ID, got {env_id!r}")
    return f"{env_id.removesuffix('-v0')}-v{version}"


def register_versions(env_id: str, entry_point: str, kwargs: dict, max_episode_steps: int,
                      walker_version_kwargs: dict[int, dict] | None = None, **spec) -> None:
    """Register the ``-v0`` ID ``env_id`` in every version of ``VERSION_KWARGS`` (those already registered are left as
    they are); ``walker_version_kwargs``: what a version changes in this walker's own kwargs (version → kwargs);
    ``spec``: further arguments of Gymnasium's ``register``."""
    for version, extra in VERSION_KWARGS.items():
        name = versioned_id(env_id, version)
        if name not in registry:
            walker_extra = (walker_version_kwargs or {}).get(version, {})
            register(id=name, entry_point=entry_point, kwargs={**kwargs, **extra, **walker_extra},
                     max_episode_steps=max_episode_steps, **spec)


def register_mujoco_envs() -> None:
    """Register every ID of ``MUJOCO_ENVS`` with Gymnasium, in every version."""
    for env_id, spec in MUJOCO_ENVS.items():
        register_versions(env_id, ENTRY_POINT, spec["kwargs"], spec["max_episode_steps"],
                          vector_entry_point=VECTOR_ENTRY_POINT)

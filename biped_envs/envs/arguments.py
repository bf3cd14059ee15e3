"""What the envs accept, checked in one place: keyword arguments, actions, render sizes and divergence.

Every env validates its numbers with ``biped_envs.models.params`` (``check_range``, ``check_integer``,
``check_pair``: real numbers only, a ``ValueError`` naming the parameter and its range); this module adds what is
common to the env classes: the names each family accepts (``env_parameters``, ``task_parameters``, which
``docs/kwargs.md`` lists: ``python scripts/kwargs_doc.py``), the action check (``checked_action``), the image size,
the bound on the rates of a state that is still a solution of the dynamics (``rate_limit``), and the batched envs'
autoreset mode, seeds and reset mask (``check_autoreset_mode``, ``env_seeds``, ``reset_rows``).
"""

from __future__ import annotations

import dataclasses
import inspect
import math

import numpy as np
from gymnasium.vector import AutoresetMode

from biped_envs.models.params import check_integer
from biped_envs.tasks import TASKS, Task

#: Task fields that are not parameters: the name, the slope the env's ``slope`` sets, the weight the env sets.
_TASK_INTERNAL = ("name", "default_slope", "weight_length")
#: Largest rendered image side (pixels): MuJoCo's offscreen buffer and pygame's surfaces are allocated whole.
MAX_IMAGE_SIDE = 16384
#: A rate at which a leg turns more than half a revolution within one integrator substep is not resolved by it:
#: the stages sample the leg's trigonometry below twice per turn, so the state that comes out is no solution of the
#: dynamics (a walker's rates are a few rad/s; the analytic walker's RK8 substep is at most 0.01 s, MuJoCo's
#: timestep 0.002 s).
MAX_TURN_PER_SUBSTEP = math.pi


def task_parameters(task: str) -> tuple[str, ...]:
    """The keyword arguments of the task ``task`` (the fields of its ``biped_envs.tasks`` class)."""
    return tuple(f.name for f in dataclasses.fields(TASKS[task]) if f.init and f.name not in _TASK_INTERNAL)


def env_parameters(env_class: type) -> tuple[str, ...]:
    """The named keyword arguments of ``env_class.__init__`` (without ``**task_kwargs``)."""
    signature = inspect.signature(env_class.__init__)
    return tuple(name for name, p in signature.parameters.items()
                 if name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY))


def check_task_kwargs(env_class: type, task, task_kwargs: dict) -> None:
    """A ``TypeError`` naming what ``env_class`` accepts if ``task_kwargs`` (its ``**task_kwargs``) holds a name
    that is no parameter of the task named ``task`` (a ``Task`` instance or an unknown name: the env says so)."""
    if not (isinstance(task, str) and task in TASKS):
        return
    known = task_parameters(task)
    unknown = sorted(set(task_kwargs) - set(known))
    if unknown:
        raise TypeError(f"{env_class.__name__} got unexpected keyword argument(s) {unknown}; it accepts "
                        f"{list(env_parameters(env_class))} and, for task {task!r}, {list(known)}")


def check_task_instance_kwargs(task, task_kwargs: dict) -> None:
    """With a ``Task`` instance, ``task_kwargs`` may only repeat what the task already holds (an ID's registered
    ``reward_version`` with a task built for it); any other value belongs on the task itself."""
    if not isinstance(task, Task):
        return
    differing = sorted(k for k, v in task_kwargs.items() if getattr(task, k, object()) != v)
    if differing:
        raise ValueError(f"task_kwargs {differing} given with a Task instance that holds other values: set them "
                         "on the task")


def check_autoreset_mode(autoreset_mode) -> AutoresetMode:
    """A batched env's ``autoreset_mode`` (an ``AutoresetMode`` or its value): next-step or same-step."""
    modes = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
    if autoreset_mode not in modes and autoreset_mode not in [m.value for m in modes]:
        raise ValueError(f"autoreset_mode must be one of {[m.value for m in modes]}, got {autoreset_mode!r}")
    return AutoresetMode(autoreset_mode)


def env_seeds(seed, num_envs: int) -> list:
    """The seed of each env of a batch from ``reset``'s ``seed``: ``s + i`` for a number ``s`` (as
    ``SyncVectorEnv`` seeds its ``gym.make`` envs), a list as it is (one per env), ``None`` for each of ``None``."""
    if seed is None or isinstance(seed, (int, np.integer)):
        return [None if seed is None else int(seed) + i for i in range(num_envs)]
    seeds = list(seed)
    if len(seeds) != num_envs:
        raise ValueError(f"seed as a list must have num_envs={num_envs} entries, got {len(seeds)}")
    return seeds


def reset_rows(reset_mask, num_envs: int, has_reset: bool) -> np.ndarray:
    """The envs a batched ``reset`` restarts: all without ``options["reset_mask"]``, else the mask's (a boolean
    array of ``num_envs`` with one True at least, after a first reset of all)."""
    if reset_mask is None:
        return np.arange(num_envs)
    mask = np.asarray(reset_mask)
    if mask.shape != (num_envs,) or mask.dtype != np.bool_ or not mask.any():
        raise ValueError(f"options['reset_mask'] must be a boolean array of shape ({num_envs},) with at "
                         f"least one True, got {reset_mask!r}")
    if not has_reset:
        raise RuntimeError("call reset() without a reset_mask first")
    return np.flatnonzero(mask)


def check_image_size(width, height) -> tuple[int, int]:
    """``(width, height)`` of rendered images, integers in [1, ``MAX_IMAGE_SIDE``]."""
    return check_integer("width", width, 1, MAX_IMAGE_SIDE), check_integer("height", height, 1, MAX_IMAGE_SIDE)


def checked_action(action, shape: tuple[int, ...]) -> np.ndarray:
    """``action`` as a float64 array of exactly ``shape``, clipped to [-1, 1]; a ``ValueError`` for another shape
    (Gymnasium's "Action dimension mismatch", as its MuJoCo envs word it), a complex, non-numeric or non-finite
    action. Finite values beyond ±1 saturate, however large."""
    try:
        array = np.asarray(action)
    except ValueError:  # a ragged nesting
        array = np.asarray(action, dtype=object)
    if array.shape != shape:
        raise ValueError(f"Action dimension mismatch. Expected {shape}, found {array.shape}")
    if array.dtype.kind not in "iuf":
        raise ValueError(f"action must be real numbers (an array of shape {shape}), got dtype {array.dtype}")
    array = array.astype(np.float64)
    if not np.isfinite(array).all():
        raise ValueError(f"action must be finite, got {action}")
    return array.clip(-1.0, 1.0)


def rate_limit(substep: float) -> float:
    """The largest rate (rad/s) an integrator substep of ``substep`` s resolves (``MAX_TURN_PER_SUBSTEP``)."""
    return MAX_TURN_PER_SUBSTEP / substep

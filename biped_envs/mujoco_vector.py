"""The batched MuJoCo walkers: ``num_envs`` ``MujocoWalkerEnv`` stepped by one call, without Gymnasium's wrappers.

``gym.make_vec("biped_envs/FootedWalkerWalk-v1", num_envs=8)`` returns a ``MujocoWalkerVectorEnv`` (every MuJoCo
ID's ``vector_entry_point``). Each env is the single env itself, so every step runs exactly the code ``gym.make``
runs and env ``i`` follows, to the last bit, the trajectory of ``gym.make(id)`` reset with seed ``s + i``. What the
batch saves is what surrounds the physics: the wrappers of ``gym.make`` (the time limit is a counter here), the
per-key merging of ``SyncVectorEnv`` (here one array per key while every env stepped, Gymnasium's own merging in
the steps where an env ends or restarts) and, under stable-baselines3, ``DummyVecEnv``'s deep copy of every info dict
(``agents.vec_env.SB3VecEnvAdapter``).

Each env keeps its own ``MjModel``: the walker switches its swing foot's contacts and its ankle servos in the model
(``biped_envs.mujoco.walker``), so one model cannot serve walkers in different phases. MuJoCo's threaded
``rollout`` does not help either: ``mj_step`` is under a third of a step's time (docs/benchmarks.md), the rest is
the per-control-step Python the single env runs between physics calls.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from biped_envs.envs.arguments import check_autoreset_mode, env_seeds, reset_rows
from biped_envs.envs.mujoco_walker import MujocoWalkerEnv
from biped_envs.models.params import check_integer


class MujocoWalkerVectorEnv(VectorEnv):
    """
    ## Description
    ``num_envs`` independent ``biped_envs.envs.MujocoWalkerEnv`` (same walker, same task, same arguments), stepped
    in one ``step`` call; spaces, rewards, ``info`` keys and episode end are the single env's, batched.

    ## Autoreset
    ``autoreset_mode`` (``metadata["autoreset_mode"]``): ``AutoresetMode.SAME_STEP`` by default (stable-baselines3's
    convention), or ``AutoresetMode.NEXT_STEP`` (``gym.make_vec(id, num_envs=n, autoreset_mode="NextStep")``), each
    entry for entry what ``SyncVectorEnv`` of ``gym.make`` envs returns in that mode (``biped_envs.vector``'s
    ``CompassGaitVectorEnv`` describes both).

    ## Seeding
    ``reset(seed=s)`` seeds env ``i`` with ``s + i``, a list env by env, ``None`` keeps each env's generator, as
    ``SyncVectorEnv`` does. ``options`` go to every env; ``init_state`` may also be ``(num_envs, 4)``, one start per
    env (basin-of-attraction maps, as ``CompassGaitVectorEnv``); ``reset_mask`` resets only those envs.

    ## Infos
    A dict of arrays over the envs with a boolean ``_key`` mask per key, as Gymnasium's ``SyncVectorEnv`` builds it.

    ## Arguments
    | Parameter | Default | Description |
    |-----------|---------|-------------|
    | ``num_envs`` | 1 | number of walkers |
    | ``max_episode_steps`` | ``None`` | truncation, as ``TimeLimit`` (``make_vec`` passes the registration's) |
    | ``autoreset_mode`` | ``AutoresetMode.SAME_STEP`` | or ``AutoresetMode.NEXT_STEP`` (or their values) |
    | ``**env_kwargs`` | | every argument of ``MujocoWalkerEnv`` (``walker``, ``task``, physics, task parameters) |

    Rendering is the single env's; here ``render_mode`` must be ``None``. ``envs`` are the single envs.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}  # the default; see autoreset_mode

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None, render_mode: str | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP, **env_kwargs: Any) -> None:
        num_envs = check_integer("num_envs", num_envs, 1)
        if max_episode_steps is not None:
            max_episode_steps = check_integer("max_episode_steps", max_episode_steps, 1)
        autoreset_mode = check_autoreset_mode(autoreset_mode)
        if render_mode is not None:
            raise ValueError("MujocoWalkerVectorEnv does not render: render a single env from gym.make, "
                             f"got render_mode={render_mode!r}")
        self.autoreset_mode = autoreset_mode
        self.envs = [MujocoWalkerEnv(**env_kwargs) for _ in range(num_envs)]
        self.num_envs = num_envs
        self.max_episode_steps = max_episode_steps
        self.render_mode = None
        self.metadata = {**self.metadata, "render_fps": self.envs[0].metadata["render_fps"],
                         "autoreset_mode": self.autoreset_mode}
        self.single_action_space = self.envs[0].action_space
        self.single_observation_space = self.envs[0].observation_space
        self.action_space = batch_space(self.single_action_space, num_envs)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self._observations = np.zeros(self.observation_space.shape)
        self._elapsed_steps = [0] * num_envs
        self._to_reset = [False] * num_envs  # next-step autoreset: the envs whose episode the last step ended
        self._has_reset = False

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        n = self.num_envs
        seeds = env_seeds(seed, n)
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=seeds[0])
        options = dict(options or {})
        envs = reset_rows(options.pop("reset_mask", None), n, self._has_reset).tolist()
        self._has_reset = True
        init_states = self._init_states(options.get("init_state"))
        infos: dict[str, Any] = {}
        for i in envs:
            env_options = options if init_states is None else {**options, "init_state": init_states[i]}
            self._observations[i], info = self.envs[i].reset(seed=seeds[i], options=env_options)
            self._elapsed_steps[i] = 0
            self._to_reset[i] = False
            infos = self._add_info(infos, info, i)
        return self._observations.copy(), infos

    def step(self, actions):
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        n = self.num_envs
        if len(actions) != n:
            raise ValueError(f"actions must have num_envs={n} rows, got {len(actions)}")
        observations = self._observations
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        limit, elapsed, same_step = self.max_episode_steps, self._elapsed_steps, \
            self.autoreset_mode == AutoresetMode.SAME_STEP
        step_infos, ended = [], []
        for i, env in enumerate(self.envs):
            if self._to_reset[i]:  # next step: the env the last step ended starts its next episode instead
                observations[i], info = env.reset()
                elapsed[i] = 0
            else:
                observations[i], rewards[i], terminated[i], _, info = env.step(actions[i])
                elapsed[i] += 1
                truncated[i] = limit is not None and elapsed[i] >= limit
                if terminated[i] or truncated[i]:
                    ended.append(i)
            step_infos.append(info)
        if not same_step:
            self._to_reset = (terminated | truncated).tolist()
        elif ended:
            infos = self._autoreset(ended, step_infos)
            return observations.copy(), rewards, terminated, truncated, infos
        return observations.copy(), rewards, terminated, truncated, self._merged(step_infos)

    def render(self):
        return None

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()

    def _autoreset(self, ended: list[int], step_infos: list[dict[str, Any]]) -> dict[str, Any]:
        """Same-step autoreset of the envs ``ended``: their terminal observation and info into ``final_obs`` and
        ``final_info``, their first observation and reset info in place of the terminal ones, merged by Gymnasium's
        ``_add_info`` in ``SyncVectorEnv``'s order."""
        infos: dict[str, Any] = {}
        for i, info in enumerate(step_infos):
            if i in ended:
                infos = self._add_info(infos, {"final_obs": self._observations[i].copy(), "final_info": info}, i)
                self._observations[i], info = self.envs[i].reset()
                self._elapsed_steps[i] = 0
            infos = self._add_info(infos, info, i)
        return infos

    def _merged(self, infos: list[dict[str, Any]]) -> dict[str, Any]:
        """The infos of the envs merged as ``_add_info`` merges them (an array per key of the first env's value
        type, a mask per key), one array per key when every env has the same keys (every env stepped)."""
        keys = infos[0].keys()
        if any(info.keys() != keys for info in infos):
            merged: dict[str, Any] = {}
            for i, info in enumerate(infos):
                merged = self._add_info(merged, info, i)
            return merged
        n, merged = self.num_envs, {}
        for key, first in infos[0].items():
            values = [info[key] for info in infos]
            if isinstance(first, np.ndarray):
                merged[key] = np.array(values, dtype=first.dtype)
            elif type(first) in (int, float, bool) or isinstance(first, np.number):
                merged[key] = np.array(values, dtype=type(first))
            else:
                array = np.full(n, None, dtype=object)
                array[:] = values
                merged[key] = array
            merged["_" + key] = np.ones(n, dtype=bool)
        return merged

    def _init_states(self, init_state) -> np.ndarray | None:
        """``options["init_state"]`` as one row per env where it is ``(num_envs, 4)``; None where it is one state
        for every env (or absent), which the single envs validate."""
        if init_state is None or np.ndim(init_state) != 2:
            return None
        states = np.asarray(init_state)
        if states.shape != (self.num_envs, 4):
            raise ValueError(f"options['init_state'] must be one gait state (4,) or one per env ({self.num_envs}, 4), "
                             f"got shape {states.shape}")
        return states

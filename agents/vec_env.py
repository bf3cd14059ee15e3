"""A Gymnasium vector env as a stable-baselines3 ``VecEnv``, so SB3 trains on the batched walkers directly.

SB3 does not take Gymnasium vector envs: its ``VecEnv`` returns ``(obs, rewards, dones, infos)`` with ``infos`` a
list of one dict per env, the terminal observation of an env that just ended in ``info["terminal_observation"]`` (its
returned observation is already the next episode's first) and ``info["TimeLimit.truncated"]`` for time-outs. That is
Gymnasium's same-step autoreset with the infos transposed, so ``SB3VecEnvAdapter`` takes a vector env whose
``metadata["autoreset_mode"]`` is ``AutoresetMode.SAME_STEP`` (the batched walkers of ``gym.make_vec``:
``biped_envs.vector.CompassGaitVectorEnv``, ``biped_envs.mujoco_vector.MujocoWalkerVectorEnv``) and only renames and
transposes.

Per step only the envs that ended get a full info dict (their terminal info, with ``terminal_observation``,
``TimeLimit.truncated`` and Monitor's ``episode`` = ``{"r": return, "l": length, "t": seconds}``, so
``ep_info_buffer``, ``is_success`` and the value bootstrap at time-outs work without a Monitor); the others get
``{}``, or the keys named in ``step_info_keys``. Building 20-key dicts for thousands of envs every step would cost
more than stepping them. ``VecMonitor`` on top works as on any ``VecEnv``.

    venv = SB3VecEnvAdapter(gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=1024))
    PPO("MlpPolicy", venv, n_steps=64, batch_size=8192).learn(5_000_000)
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import VecEnv
from stable_baselines3.common.vec_env.base_vec_env import VecEnvIndices, VecEnvObs, VecEnvStepReturn


class SB3VecEnvAdapter(VecEnv):
    """stable-baselines3 ``VecEnv`` over a Gymnasium vector env with same-step autoreset.

    :param env: the Gymnasium vector env (``metadata["autoreset_mode"]`` must be ``AutoresetMode.SAME_STEP``).
    :param step_info_keys: info keys copied into every env's info dict at every step (default: none; the envs
        that ended always get their whole terminal info).
    """

    def __init__(self, env: gym.vector.VectorEnv, step_info_keys: Sequence[str] = ()) -> None:
        mode = env.metadata.get("autoreset_mode")
        if mode != AutoresetMode.SAME_STEP:
            raise ValueError(f"SB3VecEnvAdapter needs a vector env with metadata['autoreset_mode'] = "
                             f"AutoresetMode.SAME_STEP (SB3's convention), got {mode!r}")
        self.env = env
        self.step_info_keys = tuple(step_info_keys)
        super().__init__(env.num_envs, env.single_observation_space, env.single_action_space)
        self._actions: np.ndarray | None = None
        self._episode_returns = np.zeros(self.num_envs)
        self._episode_lengths = np.zeros(self.num_envs, dtype=np.int64)
        self._t_start = time.time()

    def reset(self) -> VecEnvObs:
        seeds = None if all(seed is None for seed in self._seeds) else list(self._seeds)
        # The vector env takes one options dict for all its envs (CompassGaitVectorEnv: init_state may be per env).
        options = self._options[0] or None
        obs, infos = self.env.reset(seed=seeds, options=options)
        self.reset_infos = self._per_env_infos(infos, self.num_envs, infos.keys())
        self._reset_seeds()
        self._reset_options()
        self._episode_returns[:] = 0.0
        self._episode_lengths[:] = 0
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, infos = self.env.step(self._actions)
        dones = terminated | truncated
        self._episode_returns += rewards
        self._episode_lengths += 1
        step_infos = self._per_env_infos(infos, self.num_envs, self.step_info_keys)
        ended = np.flatnonzero(dones)
        if ended.size:
            final_info = infos["final_info"]
            for i in ended:
                info = {key: _item(value[i]) for key, value in final_info.items()
                        if not key.startswith("_") and final_info["_" + key][i]}
                info["terminal_observation"] = infos["final_obs"][i]
                info["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                info["episode"] = {"r": float(self._episode_returns[i]), "l": int(self._episode_lengths[i]),
                                   "t": round(time.time() - self._t_start, 6)}
                step_infos[i].update(info)
            self._episode_returns[ended] = 0.0
            self._episode_lengths[ended] = 0
        return obs, rewards.astype(np.float32), dones, step_infos

    def close(self) -> None:
        self.env.close()

    # --- the VecEnv attribute interface: each env's own where the vector env holds single envs (``envs``, as
    # SyncVectorEnv and MujocoWalkerVectorEnv do); else the batch is one object, so every index sees the same one ---
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        if hasattr(self.env, "envs"):
            return [getattr(self.env.envs[i], attr_name) for i in self._get_indices(indices)]
        return [getattr(self.env, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        if hasattr(self.env, "envs"):
            for i in self._get_indices(indices):
                setattr(self.env.envs[i], attr_name, value)
            return
        if len(list(self._get_indices(indices))) != self.num_envs:
            raise ValueError("the envs of a batched env share their attributes: set_attr applies to all of them")
        setattr(self.env, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        if hasattr(self.env, "envs"):
            return [getattr(self.env.envs[i], method_name)(*method_args, **method_kwargs)
                    for i in self._get_indices(indices)]
        result = getattr(self.env, method_name)(*method_args, **method_kwargs)
        return [result] * len(list(self._get_indices(indices)))

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None] * self.num_envs

    @staticmethod
    def _per_env_infos(infos: dict[str, Any], num_envs: int, keys) -> list[dict[str, Any]]:
        per_env: list[dict[str, Any]] = [{} for _ in range(num_envs)]
        for key in keys:
            if key.startswith("_") or key not in infos or isinstance(infos[key], dict):
                continue
            values, present = infos[key], infos["_" + key]
            for i in np.flatnonzero(present):
                per_env[i][key] = _item(values[i])
        return per_env


def _item(value: Any) -> Any:
    """A numpy scalar as the Python number it holds (the single env's info types); anything else as it is."""
    return value.item() if isinstance(value, np.generic) else value

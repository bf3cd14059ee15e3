"""The batched analytic walker: ``num_envs`` compass gaits stepped together by one parallel kernel.

``gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=4096)`` returns a ``CompassGaitVectorEnv`` (it is every
analytic ID's ``vector_entry_point``). Its physics is ``biped_envs.models.batch.step_walkers``, a numba ``prange``
of the ``walker_step`` that ``CompassGaitEnv`` calls, and its task logic and ``info`` are the same functions the
single env calls, on arrays; so each env of the batch follows, to the last bit, the trajectory ``gym.make`` gives it
for the same seed and actions.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from biped_envs.envs.compass_gait import MAX_SUBSTEP, CompassGaitEnv, initial_walker_state, walker_info
from biped_envs.models import walker as wk
from biped_envs.models.batch import HIP_X, N_OBS, N_READOUT, read_walkers, step_walkers, walker_readout
from biped_envs.models.compass_gait import N_INPUT, U_HIP, U_PUSH_X, U_TRAILING_ANKLE, WORK
from biped_envs.tasks import Start, StepOutcome, validated_gait_state


class CompassGaitVectorEnv(VectorEnv):
    """
    ## Description
    ``num_envs`` independent copies of ``biped_envs.envs.CompassGaitEnv`` (same walker, same task, same arguments)
    advanced by one batched kernel: ``walker_step`` on each row of a ``(num_envs, N_WALKER)`` array in a numba
    ``prange``, every env meeting its own heel strikes, toe-offs and falls exactly inside the control step. The
    spaces, rewards, ``info`` keys and episode end are those of the single env (see its docstring), batched.

    ## Autoreset
    ``metadata["autoreset_mode"]`` is ``AutoresetMode.SAME_STEP``: an env whose episode ends (terminated, or
    truncated at ``max_episode_steps``) is reset inside that same ``step``. The step returns its terminal reward,
    ``terminated`` and ``truncated``, but the first observation of its next episode; the terminal observation is in
    ``infos["final_obs"]`` (an object array, ``None`` for the envs that did not end) and the terminal info in
    ``infos["final_info"]`` (a dict of arrays with its own ``_key`` masks), as Gymnasium's ``SyncVectorEnv`` does in
    this mode. No step is wasted on a reset, and stable-baselines3's ``VecEnv`` convention is the same
    (``agents.vec_env.SB3VecEnvAdapter``).

    ## Seeding
    ``reset(seed=s)`` gives env ``i`` the generator ``gymnasium.utils.seeding.np_random(s + i)``, what
    ``SyncVectorEnv`` gives its ``i``-th ``gym.make`` env; a list seeds env by env; ``None`` keeps each env's
    generator (a fresh one on the first reset). Every random draw of an env (its start, pushes, stops) comes from its
    own generator in the order the single env makes it, so env ``i`` reproduces ``gym.make(id)`` reset with seed
    ``s + i`` under the same actions, autoresets included.

    ## Infos
    A dict of arrays over the envs with a boolean ``_key`` mask per key, as Gymnasium vector envs return them:
    numbers and booleans as float/int/bool arrays, ``post_impact_state`` as ``(num_envs, 4)``, ``phase`` and
    ``fall_reason`` as object arrays of strings. An env reset in this step carries its reset info, without
    ``reward_<term>`` entries (their mask is ``False`` there).

    ## Reset options
    ``init_state``: ``(4,)`` for every env or ``(num_envs, 4)``, one post-impact state per env (basin-of-attraction
    maps); ``reset_mask``: a ``(num_envs,)`` boolean array, reset only those envs (Gymnasium 1.x).

    ## Arguments
    | Parameter | Default | Description |
    |-----------|---------|-------------|
    | ``num_envs`` | 1 | number of walkers |
    | ``max_episode_steps`` | ``None`` | truncation, as ``TimeLimit`` (``make_vec`` passes the registration's) |
    | ``**env_kwargs`` | | every argument of ``CompassGaitEnv`` (``task``, physics, ``dt``, task parameters) |

    Rendering is the single env's; here ``render_mode`` must be ``None``.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None, render_mode: str | None = None,
                 **env_kwargs: Any) -> None:
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be an integer >= 1, got {num_envs!r}")
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool)
                                              or int(max_episode_steps) != max_episode_steps
                                              or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be None or an integer >= 1, got {max_episode_steps!r}")
        if render_mode is not None:
            raise ValueError("CompassGaitVectorEnv does not render: render a single env from gym.make, "
                             f"got render_mode={render_mode!r}")
        # A single env from the same arguments validates them and holds the walker's parameters, the task and the
        # spaces; it is never stepped. The task serves the whole batch in its array form.
        self._template = CompassGaitEnv(**env_kwargs)
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.render_mode = None
        self.task = self._template.task
        self.params = self._template.params
        self.dt = self._template.dt
        self.metadata = {**self.metadata, "render_fps": self._template.metadata["render_fps"]}

        self.single_action_space = self._template.action_space
        self.single_observation_space = self._template.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

        n = self.num_envs
        self._p = self.params.as_array()
        self._torque_scale = self._template._torque_scale
        self._states = np.zeros((n, wk.N_WALKER))
        self._inputs = np.zeros((n, N_INPUT))
        self._readouts = np.zeros((n, N_READOUT))
        self._time = np.zeros(n)
        self._elapsed_steps = np.zeros(n, dtype=np.int64)
        self._start_x = np.zeros(n)
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._has_reset = False

    # --- Gymnasium API ----------------------------------------------------------------------------------------
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        n = self.num_envs
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=None if seed is None else int(seed))
            seeds = [None if seed is None else int(seed) + i for i in range(n)]
        else:
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"seed as a list must have num_envs={n} entries, got {len(seeds)}")
        options = dict(options or {})
        envs = self._reset_envs_from_mask(options.pop("reset_mask", None))
        init_state = options.get("init_state")
        for i in envs:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
        self._reset_envs(envs, self._template._init_state if init_state is None else init_state)
        info = walker_info(self.task, self.params, self._states[envs], self._readouts[envs], self._start_x[envs],
                           self._time[envs], {})
        present = np.zeros(n, dtype=bool)
        present[envs] = True
        return self._readouts[:, :N_OBS].copy(), _batched_infos(info, envs, present)

    def step(self, actions):
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, 3)
        if not np.isfinite(actions).all():
            raise ValueError("actions must be finite")
        actions = actions.clip(-1.0, 1.0)
        states, inputs, task = self._states, self._inputs, self.task
        inputs[:, U_HIP:U_TRAILING_ANKLE + 1] = actions * self._torque_scale
        inputs[:, U_PUSH_X] = task.push_force(self._time, self._rngs)
        x_before, work_before = self._readouts[:, HIP_X].copy(), states[:, WORK].copy()
        # Step and readout in one pass over the rows; a walker the task stops at its heel strike is read again.
        step_walkers(states, inputs, self._p, self.dt, MAX_SUBSTEP, self._readouts)
        struck = np.flatnonzero((states[:, wk.HEEL_STRUCK] != 0.0) & (states[:, wk.MODE] == wk.SINGLE))
        if struck.size:
            stopped = struck[task.stop_at_heel_strike([self._rngs[i] for i in struck])]
            for i in stopped:
                wk.come_to_rest(states[i])
                walker_readout(states[i], inputs[i], self._p, self._readouts[i])
        self._time += self.dt
        self._elapsed_steps += 1
        fallen = states[:, wk.MODE] == wk.FALLEN
        outcome = StepOutcome(dx=self._readouts[:, HIP_X] - x_before, dt=self.dt,
                              positive_work=states[:, WORK] - work_before, action=actions, fallen=fallen)
        terms = task.reward_terms(outcome)
        rewards = sum(terms.values())
        info = walker_info(task, self.params, states, self._readouts, self._start_x, self._time, terms)
        observations = self._readouts[:, :N_OBS].copy()
        terminated = fallen
        truncated = (self._elapsed_steps >= self.max_episode_steps if self.max_episode_steps is not None
                     else np.zeros(self.num_envs, dtype=bool))
        everywhere = np.ones(self.num_envs, dtype=bool)
        infos = _batched_infos(info, slice(None), everywhere)
        ended = np.flatnonzero(terminated | truncated)
        if ended.size:
            infos = self._autoreset(ended, observations, info, infos)
        return observations, rewards, terminated, truncated, infos

    def render(self):
        return None

    # --- helpers ----------------------------------------------------------------------------------------------
    @property
    def torque_limits(self) -> np.ndarray:
        """Torque (N·m) of each action entry at ±1: hip, stance ankle, trailing ankle."""
        return self._torque_scale.copy()

    @property
    def states(self) -> np.ndarray:
        """The complete walker arrays ``(num_envs, N_WALKER)`` (see ``biped_envs.models.walker``), a copy."""
        return self._states.copy()

    def _reset_envs_from_mask(self, reset_mask) -> np.ndarray:
        if reset_mask is None:
            self._has_reset = True
            return np.arange(self.num_envs)
        mask = np.asarray(reset_mask)
        if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
            raise ValueError(f"options['reset_mask'] must be a boolean array of shape ({self.num_envs},) with at "
                             f"least one True, got {reset_mask!r}")
        if not self._has_reset:
            raise RuntimeError("call reset() without a reset_mask first")
        return np.flatnonzero(mask)

    def _validated_init_states(self, init_state, envs: np.ndarray) -> np.ndarray:
        """``init_state`` (``(4,)`` for all, or ``(num_envs, 4)``) as the rows of ``envs``, validated as the single
        env validates one."""
        states = np.asarray(init_state, dtype=np.float64)
        if states.ndim == 2 and states.shape[0] == self.num_envs:
            return np.array([validated_gait_state(row) for row in states[envs]])
        return np.broadcast_to(validated_gait_state(states), (envs.size, 4))

    def _reset_envs(self, envs: np.ndarray, init_state) -> None:
        """Start new episodes in ``envs`` (what ``CompassGaitEnv.reset`` does, for those rows)."""
        rngs = [self._rngs[i] for i in envs]
        if init_state is not None:
            start = Start(gait_state=self._validated_init_states(init_state, envs))
        else:
            start = self.task.sample_start(rngs)
        self._states[envs] = initial_walker_state(start)
        self.task.reset_disturbances(rngs, envs=None if envs.size == self.num_envs else envs)
        self._inputs[envs] = 0.0
        self._time[envs] = 0.0
        self._elapsed_steps[envs] = 0
        readouts = np.empty((envs.size, N_READOUT))
        read_walkers(self._states[envs], self._inputs[envs], self._p, readouts)
        self._readouts[envs] = readouts
        self._start_x[envs] = readouts[:, HIP_X]

    def _autoreset(self, ended: np.ndarray, observations: np.ndarray, info: dict[str, np.ndarray],
                   infos: dict[str, Any]) -> dict[str, Any]:
        """Same-step autoreset of the envs ``ended``: terminal observation and info into ``final_obs`` and
        ``final_info``, then their first observation and reset info in place of the terminal ones."""
        ended_mask = np.zeros(self.num_envs, dtype=bool)
        ended_mask[ended] = True
        final_obs = np.full(self.num_envs, None, dtype=object)
        for i in ended:
            final_obs[i] = observations[i].copy()
        final_info = _batched_infos(info, slice(None), ended_mask)
        self._reset_envs(ended, self._template._init_state)
        observations[ended] = self._readouts[ended, :N_OBS]
        reset_info = walker_info(self.task, self.params, self._states[ended], self._readouts[ended],
                                 self._start_x[ended], self._time[ended], {})
        for key, value in info.items():
            infos[key] = value.copy()
            if key in reset_info:
                infos[key][ended] = reset_info[key]
            elif ended.size < self.num_envs:  # a reward term: the reset info has none
                infos[key][ended] = 0
                infos["_" + key] = ~ended_mask
            else:  # ... and no env has it now
                del infos[key], infos["_" + key]
        infos["final_obs"], infos["_final_obs"] = final_obs, ended_mask
        infos["final_info"], infos["_final_info"] = final_info, ended_mask.copy()
        return infos


def _batched_infos(info: dict[str, np.ndarray], rows, present: np.ndarray) -> dict[str, Any]:
    """``info`` (arrays over the envs ``rows``) as a Gymnasium vector-env info dict over all the envs, each key with
    its ``_key`` mask ``present``."""
    n = present.shape[0]
    infos: dict[str, Any] = {}
    for key, value in info.items():
        value = np.asarray(value)
        if not isinstance(rows, slice):
            full = np.zeros((n, *value.shape[1:]), dtype=value.dtype) if value.dtype != object else \
                np.full(n, None, dtype=object)
            full[rows] = value
            value = full
        infos[key] = value
        infos["_" + key] = present.copy()
    return infos

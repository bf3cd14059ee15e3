"""The batched analytic walker: ``num_envs`` compass gaits stepped together by one parallel kernel.

``gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=4096)`` returns a ``CompassGaitVectorEnv`` (it is every
analytic ID's ``vector_entry_point``). A step is one pass of ``biped_envs.models.batch.step_envs`` over the rows, on
every core: the ``walker_step`` that ``CompassGaitEnv`` calls (walkers in plain single support advanced side by
side in vector instructions, with the same numbers: ``biped_envs.models.lanes``), the readout, and the reward terms,
episode end and ``info`` numbers of ``batch.env_outputs_row``, the function the single env calls on its one walker.
What is left to Python is what needs each env's random generator (starts, pushes, stops, in the order the single
env draws them) and the dict of arrays Gymnasium returns. So each env of the batch follows, to the last bit, the
trajectory ``gym.make`` gives it for the same seed and actions.

A task the kernels do not know (a ``Task`` subclass: ``Task.kernel_coefficients`` is None) takes the generic path:
the physics batched as above, then the task's methods and ``walker_info`` on arrays, as the single env does.
"""

from __future__ import annotations

import os
import sys
from functools import partial
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from biped_envs.envs.arguments import check_autoreset_mode, checked_action, env_seeds, reset_rows
from biped_envs.envs.compass_gait import (
    _FALL_REASONS,
    FOOT_INFO,
    _PHASE_NAMES,
    MAX_SUBSTEP,
    OBS_DBETA,
    OBS_DTH_ST,
    CompassGaitEnv,
    diverge,
    info_from_outputs,
    start_arrays,
    validated_start_state,
    walker_info,
)
from biped_envs.models import batch as bt
from biped_envs.models import walker as wk
from biped_envs.models.batch import HIP_X, N_OBS, N_READOUT, step_walkers, walker_readout
from biped_envs.models.compass_gait import N_INPUT, U_HIP, U_PUSH_X, U_TRAILING_ANKLE, WORK
from biped_envs.models.params import check_integer
from biped_envs.tasks import Start, StepOutcome, Task


class CompassGaitVectorEnv(VectorEnv):
    """
    ## Description
    ``num_envs`` independent copies of ``biped_envs.envs.CompassGaitEnv`` (same walker, same task, same arguments)
    advanced by one batched kernel: ``walker_step`` on each row of a ``(num_envs, N_WALKER)`` array, in chunks on a
    thread pool, every env meeting its own heel strikes, toe-offs and falls exactly inside the control step. The
    spaces, rewards, ``info`` keys and episode end are those of the single env (see its docstring), batched.

    ## Autoreset
    ``autoreset_mode`` (``metadata["autoreset_mode"]``) is ``AutoresetMode.SAME_STEP`` by default, or
    ``AutoresetMode.NEXT_STEP`` (``gym.make_vec(id, num_envs=n, autoreset_mode="NextStep")``), each entry for entry
    what ``SyncVectorEnv`` returns in that mode. Next step, Gymnasium's default (its vector wrappers such as
    ``NormalizeObservation`` need it): the step that ends an episode returns its terminal observation and info, and
    the env's next ``step`` resets it instead of stepping (the first observation of the new episode, reward 0,
    neither end, the reset info). Same step: an env whose episode ends (terminated, or
    truncated at ``max_episode_steps``) is reset inside that same ``step``. The step returns its terminal reward,
    ``terminated`` and ``truncated``, but the first observation of its next episode; the terminal observation is in
    ``infos["final_obs"]`` (an object array, ``None`` for the envs that did not end) and the terminal info in
    ``infos["final_info"]`` (a dict of arrays with its own ``_key`` masks, zeros and ``None`` for the envs that did
    not end), entry for entry what Gymnasium's ``SyncVectorEnv`` returns in this mode. No step is wasted on a reset,
    and stable-baselines3's ``VecEnv`` convention is the same (``agents.vec_env.SB3VecEnvAdapter``).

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
    | ``autoreset_mode`` | ``AutoresetMode.SAME_STEP`` | or ``AutoresetMode.NEXT_STEP`` (or their values) |
    | ``**env_kwargs`` | | every argument of ``CompassGaitEnv`` (``task``, physics, ``dt``, task parameters) |

    Rendering is the single env's; here ``render_mode`` must be ``None``.
    """

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}  # the default; see autoreset_mode

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None, render_mode: str | None = None,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.SAME_STEP, **env_kwargs: Any) -> None:
        num_envs = check_integer("num_envs", num_envs, 1)
        _check_memory(num_envs)
        if max_episode_steps is not None:
            max_episode_steps = check_integer("max_episode_steps", max_episode_steps, 1)
        self.autoreset_mode = check_autoreset_mode(autoreset_mode)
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
        self.metadata = {**self.metadata, "render_fps": self._template.metadata["render_fps"],
                         "autoreset_mode": self.autoreset_mode}

        self.single_action_space = self._template.action_space
        self.single_observation_space = self._template.observation_space
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)

        n = self.num_envs
        self._p = self.params.as_array()
        self._torque_scale = self._template._torque_scale
        self._states = np.zeros((n, wk.N_WALKER))
        self._states_before = np.zeros((n, wk.N_WALKER))  # at the start of the step, for a row that diverges
        self._max_rate = self._template._max_rate
        self._to_reset = np.zeros(n, dtype=bool)  # next-step autoreset: the envs whose episode the last step ended
        self._inputs = np.zeros((n, N_INPUT))
        self._readouts = np.zeros((n, N_READOUT))
        self._time = np.zeros(n)
        self._elapsed_steps = np.zeros(n, dtype=np.int64)
        self._start_x = np.zeros(n)
        self._actions = np.zeros((n, 3))  # the last actions, clipped
        self._before = np.zeros((n, 2))  # hip position and work before the step, for the reward
        self._everywhere = np.ones(n, dtype=bool)
        self._generic_terms: tuple[str, ...] = ()
        self._rngs: list[np.random.Generator | None] = [None] * n
        # The arrays a step returns (observations and output tables) and the terminal copies for final_info.
        self._step_arrays = _Recycled(partial(_step_arrays, n))
        self._terminal = _TerminalTables(n)
        self._labels = _InfoLabels()
        self._has_reset = False

    # --- Gymnasium API ----------------------------------------------------------------------------------------
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        n = self.num_envs
        seeds = env_seeds(seed, n)
        if seed is None or isinstance(seed, (int, np.integer)):
            super().reset(seed=seeds[0])
        options = dict(options or {})
        envs = reset_rows(options.pop("reset_mask", None), n, self._has_reset)
        self._has_reset = True
        init_state = options.get("init_state")
        for i in envs:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
        self._reset_envs(envs, self._template._init_state if init_state is None else init_state)
        self._to_reset[envs] = False
        # The envs not reset report nothing (zeros, None labels, under a False mask), as SyncVectorEnv's do.
        outputs = bt.new_outputs(n, np.zeros)
        self._outputs(envs, False, outputs, self._actions, self.task.kernel_coefficients())
        present = np.zeros(n, dtype=bool)
        present[envs] = True
        info = info_from_outputs(outputs, ())
        info["phase"][~present] = info["fall_reason"][~present] = None
        return self._readouts[:, :N_OBS].copy(), _masked(info, present)

    def step(self, actions):
        if not self._has_reset:
            raise RuntimeError("call reset() before step()")
        shape = (self.num_envs, 3)
        # Never reshaped (a (3, n) array would mix the envs' actions); float arrays go to the kernel as they are.
        if not (isinstance(actions, np.ndarray) and actions.shape == shape
                and actions.dtype in (np.float32, np.float64)):
            actions = checked_action(actions, shape)
        if not bt.clip_actions(actions, self._actions):
            raise ValueError("actions must be finite")
        actions, states, task = self._actions, self._states, self.task
        # Next-step autoreset: the envs the last step ended start their next episode instead of stepping (their
        # draws first, as SyncVectorEnv's reset() makes them); the batch steps them along, and they are put back.
        restarted = np.flatnonzero(self._to_reset)
        restart = self._reset_envs(restarted, self._template._init_state) if restarted.size else None
        np.copyto(self._states_before, states)
        push = task.push_force(self._time, self._rngs)  # at the time the step starts
        self._time += self.dt
        self._elapsed_steps += 1
        coefficients = task.kernel_coefficients()
        observations, *outputs = self._step_arrays.take()
        outputs = tuple(outputs)
        if coefficients is not None:  # physics, readout, reward and info in one pass over the rows
            bt.step_envs(states, self._inputs, self._readouts, observations, actions, push, self._torque_scale,
                         self._before, self._time, self._start_x, outputs, coefficients, self._p, self.dt,
                         MAX_SUBSTEP)
        else:
            outputs = self._step_generic(actions, push, observations)
        # A walker the task stops at its heel strike is read, and reports, again.
        # (Task's own stop_at_heel_strike draws nothing and stops nothing: Passive, Walk and Start skip this.)
        stops = type(task).stop_at_heel_strike is not Task.stop_at_heel_strike
        F, B, I, _ = bt.columns(outputs)
        if restart is not None:
            B[bt.B_HEEL_STRIKE, restarted] = False  # their step does not count
        struck = np.flatnonzero(B[bt.B_HEEL_STRIKE] & (I[bt.I_MODE] == wk.SINGLE)) if stops else ()
        if len(struck):
            stopped = struck[task.stop_at_heel_strike([self._rngs[i] for i in struck])]
            for i in stopped:
                wk.come_to_rest(states[i])
                walker_readout(states[i], self._inputs[i], self._p, self._readouts[i])
                observations[i] = self._readouts[i, :N_OBS]
            if stopped.size:
                self._outputs(stopped, True, outputs, actions, coefficients)
        self._diverge(observations, outputs, actions, coefficients, restarted)
        if restart is not None:
            bt.start_envs(restarted, *restart, self._states, self._inputs, self._readouts, observations, self._time,
                          self._start_x, self._p)
            self._elapsed_steps[restarted] = 0
            self._outputs(restarted, False, outputs, actions, coefficients)
            F[bt.F_REWARD, restarted] = 0.0
            B[bt.B_TERMINATED, restarted] = False
        rewards, terminated = F[bt.F_REWARD], B[bt.B_TERMINATED]
        truncated = (self._elapsed_steps >= self.max_episode_steps if self.max_episode_steps is not None
                     else np.zeros(self.num_envs, dtype=bool))
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            np.logical_or(terminated, truncated, out=self._to_reset)
            ended = restarted
        else:
            ended = np.flatnonzero(terminated | truncated)
        if not ended.size:
            info = info_from_outputs(outputs, self._term_names(coefficients), self._labels.of(outputs))
            return observations, rewards, terminated, truncated, _masked(info, self._everywhere)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            return observations, rewards, terminated, truncated, self._infos_without_terms(ended, outputs,
                                                                                           coefficients)
        infos = self._autoreset(ended, observations, outputs, coefficients)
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

    def _validated_init_states(self, init_state, envs: np.ndarray) -> np.ndarray:
        """``init_state`` (``(4,)`` for all, or ``(num_envs, 4)``) as the rows of ``envs``, validated as the single
        env validates one."""
        states = np.asarray(init_state)
        if states.ndim == 2 and states.shape[0] == self.num_envs:
            return np.array([validated_start_state(row, self.params) for row in states[envs]])
        return np.broadcast_to(validated_start_state(init_state, self.params), (envs.size, 4))

    def _term_names(self, coefficients: np.ndarray | None) -> tuple[str, ...]:
        """The names of the reward terms in the outputs, under the task's ``coefficients`` of this step."""
        if coefficients is not None:
            return self.task.kernel_term_names()
        return self._generic_terms

    def _reset_envs(self, envs: np.ndarray, init_state, observations: np.ndarray | None = None) -> tuple:
        """Start new episodes in ``envs`` (what ``CompassGaitEnv.reset`` does, for those rows), their first
        observations into ``observations`` (n × ``N_OBS``) if given. Returns the start (``start_arrays``)."""
        rngs = [self._rngs[i] for i in envs]
        if init_state is not None:
            start = Start(gait_state=self._validated_init_states(init_state, envs))
        else:
            start = self.task.sample_start(rngs)
        gait, half_angle, from_gait = start_arrays(start)
        if observations is None:
            observations = np.empty((self.num_envs, N_OBS))
        bt.start_envs(envs, gait, half_angle, from_gait, self._states, self._inputs, self._readouts, observations,
                      self._time, self._start_x, self._p)
        self.task.reset_disturbances(rngs, envs=None if envs.size == self.num_envs else envs)
        self._elapsed_steps[envs] = 0
        return gait, half_angle, from_gait

    def _diverge(self, observations: np.ndarray, outputs, actions: np.ndarray, coefficients,
                 restarted: np.ndarray) -> None:
        """``CompassGaitEnv.step``'s divergence test on every row: a row whose reward is not finite or whose rates
        left ``rates_limit`` goes back to its state before the step, fallen with reason ``"diverged"``. One
        reduction over the rates when no row diverged (nearly always)."""
        rewards, rates, limit = outputs[0][bt.F_REWARD], observations[:, OBS_DTH_ST:OBS_DBETA + 1], self._max_rate
        if np.abs(rates).max() <= limit and np.isfinite(rewards.sum()):
            return
        rates = np.abs(rates[:, [0, 1, OBS_DBETA - OBS_DTH_ST]])
        bad = np.flatnonzero(~(rates.max(axis=1) <= limit) | ~np.isfinite(rewards[:self.num_envs]))
        bad = np.setdiff1d(bad, restarted, assume_unique=True)
        if not bad.size:
            return
        for i in bad:
            diverge(self._states[i], self._states_before[i])
            walker_readout(self._states[i], self._inputs[i], self._p, self._readouts[i])
            observations[i] = self._readouts[i, :N_OBS]
        self._outputs(bad, True, outputs, actions, coefficients)

    def _autoreset(self, ended: np.ndarray, observations: np.ndarray, outputs, coefficients) -> dict[str, Any]:
        """Same-step autoreset of the envs ``ended``: terminal observation and info into ``final_obs`` and
        ``final_info``, then their first observation and reset info in place of the terminal ones (the reward and
        the episode end stay the terminal ones)."""
        n, terms = self.num_envs, self._term_names(coefficients)
        ended_mask = np.zeros(n, dtype=bool)
        ended_mask[ended] = True
        final_obs = np.full(n, None, dtype=object)
        for i, observation in zip(ended.tolist(), observations[ended]):  # views of one copy
            final_obs[i] = observation
        *terminal, phase, fall_reason = self._terminal.of(ended, outputs)
        final_info = _masked(info_from_outputs(terminal, terms, (phase, fall_reason)), ended_mask)
        self._reset_envs(ended, self._template._init_state, observations)
        self._outputs(ended, False, outputs, self._actions, coefficients)  # reward terms 0 there
        infos = self._infos_without_terms(ended, outputs, coefficients)
        infos["final_obs"], infos["_final_obs"] = final_obs, ended_mask
        infos["final_info"], infos["_final_info"] = final_info, ended_mask.copy()
        return infos

    def _infos_without_terms(self, reset: np.ndarray, outputs, coefficients) -> dict[str, Any]:
        """The infos of ``outputs`` where the envs ``reset`` carry their reset info, which has no reward terms (their
        ``_reward_<term>`` masks are False; no such key when every env was reset), as SyncVectorEnv merges them."""
        terms = self._term_names(coefficients)
        infos = _masked(info_from_outputs(outputs, terms, self._labels.of(outputs)), self._everywhere)
        stepped = np.ones(self.num_envs, dtype=bool)
        stepped[reset] = False
        for name in terms:
            if reset.size < self.num_envs:
                infos["_reward_" + name] = stepped
            else:
                del infos["reward_" + name], infos["_reward_" + name]
        return infos

    # --- outputs -----------------------------------------------------------------------------------------------
    def _outputs(self, rows: np.ndarray, stepped: bool, outputs, actions: np.ndarray, coefficients) -> None:
        """The outputs (``batch.env_outputs_row``) of the envs ``rows`` after a step (``stepped``, under the clipped
        ``actions``) or a reset, into their columns of ``outputs``, under the task's ``coefficients`` (None: the
        task's methods)."""
        if coefficients is None:
            self._outputs_generic(rows, stepped, outputs, actions)
            return
        bt.env_outputs(rows, stepped, self._states, self._readouts, actions, self._before, self._time,
                       self._start_x, outputs, coefficients, self._p, self.dt)

    def _step_generic(self, actions: np.ndarray, push, observations: np.ndarray):
        """``bt.step_envs`` for a task the kernels do not know: the physics batched, the task's methods on arrays.
        Returns the outputs, with as many reward terms as the task has."""
        self._inputs[:, U_HIP:U_TRAILING_ANKLE + 1] = actions * self._torque_scale
        self._inputs[:, U_PUSH_X] = push
        self._before[:, 0], self._before[:, 1] = self._readouts[:, HIP_X], self._states[:, WORK]
        step_walkers(self._states, self._inputs, self._p, self.dt, MAX_SUBSTEP, self._readouts)
        observations[:] = self._readouts[:, :N_OBS]
        outputs = bt.new_outputs(self.num_envs, n_terms=0)
        terms = self._outputs_generic(np.arange(self.num_envs), True, outputs, actions)
        if len(terms) == 0:
            return outputs
        F = np.empty((bt.F_TERMS + len(terms), outputs[0].shape[1]))
        F[:bt.F_TERMS] = outputs[0]
        F[bt.F_TERMS:, :self.num_envs] = np.array(list(terms.values()))
        return (F, *outputs[1:])

    def _outputs_generic(self, rows: np.ndarray, stepped: bool, outputs, actions: np.ndarray) -> dict:
        """``_outputs`` by ``walker_info`` and the task's ``reward_terms``, which it returns (those that fit the
        tables are written into them)."""
        F, B, I, P = outputs
        states, readouts = self._states[rows], self._readouts[rows]
        terms = {}
        if stepped:
            fallen = states[:, wk.MODE] == wk.FALLEN
            outcome = StepOutcome(dx=readouts[:, HIP_X] - self._before[rows, 0], dt=self.dt,
                                  positive_work=states[:, WORK] - self._before[rows, 1], action=actions[rows],
                                  fallen=fallen)
            terms = self.task.reward_terms(outcome)
            self._generic_terms = tuple(terms)
            F[bt.F_REWARD, rows] = sum(terms.values())
            B[bt.B_TERMINATED, rows] = fallen
        info = walker_info(self.task, self.params, states, readouts, self._start_x[rows], self._time[rows], terms)
        F[bt.F_TERMS:, rows] = 0.0
        for k, value in enumerate(list(terms.values())[:F.shape[0] - bt.F_TERMS]):
            F[bt.F_TERMS + k, rows] = value
        for key, row in _GENERIC_FLOATS.items():
            F[row, rows] = info[key]
        for key, row in _GENERIC_BOOLS.items():
            B[row, rows] = info[key]
        I[bt.I_STEPS, rows] = info["steps_taken"]
        I[bt.I_MODE, rows] = states[:, wk.MODE]
        I[bt.I_FALL_REASON, rows] = states[:, wk.FALL_REASON]
        P[rows] = info["post_impact_state"]
        return terms


# Where the generic path (_outputs_generic) puts walker_info's entries in the output tables.
_GENERIC_FLOATS = {"x_position": bt.F_X_POSITION, "x_velocity": bt.F_X_VELOCITY, "distance": bt.F_DISTANCE,
                   "zmp": bt.F_ZMP, "positive_work": bt.F_POSITIVE_WORK, "cot": bt.F_COT, **FOOT_INFO}
_GENERIC_BOOLS = {"heel_strike": bt.B_HEEL_STRIKE, "zmp_in_support": bt.B_ZMP_IN_SUPPORT, "slip": bt.B_SLIP,
                  "fallen": bt.B_FALLEN, "is_success": bt.B_SUCCESS}


def _check_memory(num_envs: int) -> None:
    """A ValueError up front if the arrays of ``num_envs`` envs exceed this machine's memory."""
    per_env = (2 * wk.N_WALKER + N_INPUT + N_READOUT + 10) * 8  # states (and their copy), inputs, readouts, rest
    # the recycled step and terminal sets, and the infos' masks and labels a step builds
    per_env += (_Recycled.KEEP * 2) * sum(a.nbytes for a in _step_arrays(1)) + 64 * 8
    need = num_envs * per_env
    try:
        have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # not a POSIX system: no bound known
        return
    if need > have:
        raise ValueError(f"num_envs={num_envs} would need about {need / 2**30:.3g} GiB for the batch's arrays "
                         f"({per_env} bytes an env); this machine has {have / 2**30:.3g} GiB")


def _step_arrays(n: int) -> tuple[np.ndarray, ...]:
    """The arrays a step of ``n`` envs returns: observations, then the output tables."""
    return np.empty((n, N_OBS)), *bt.new_outputs(n)


class _Recycled:
    """A few sets of arrays for what a step returns, each set handed out again once nothing but this holds any of
    its arrays (nor a view of one): the caller has dropped that step's results.

    Fresh arrays of a step's size (hundreds of KiB) come from pages the allocator has just handed back to the
    system, and the first touch of each page is a fault: at 4096 envs 40-240 faults per step, 0.1-0.4 ms of system
    time (bench.micro, load ~3.6). A set still referenced (observations or infos kept, as a rollout may keep them)
    is never written again; a new one is made.
    """

    KEEP = 3  # sets: the one the caller holds, the one it is dropping, one spare

    def __init__(self, make) -> None:
        self._make = make
        self._sets: list[tuple[np.ndarray, ...]] = []

    def take(self) -> tuple[np.ndarray, ...]:
        for arrays in self._sets:
            if _most_references(arrays) <= _UNREFERENCED:
                return arrays
        arrays = self._make()
        if len(self._sets) < self.KEEP:
            self._sets.append(arrays)
        else:
            self._sets[len(self._sets) - 1] = arrays
        return arrays


class _Labels:
    """``names[codes]``, an object array of strings, built by updating a recycled array (``_Recycled``'s rule) where
    its codes differ: making a 4096-entry object array costs ~30 us (a reference count per entry), and from one step
    to the next only the few envs that change phase, fall or reset change label."""

    # Fewer envs than this are labelled afresh: the recycled array's bookkeeping costs ~3 us a call, a fresh array
    # of 64 labels 0.2 us, of 1024 5 us.
    DIRECT_BELOW = 512

    def __init__(self, names: np.ndarray) -> None:
        self._names = names
        self._sets: list[tuple[np.ndarray]] = []  # 1-tuples, as _most_references counts them
        self._codes: list[np.ndarray] = []  # the codes each array was last built from

    def of(self, codes: np.ndarray) -> np.ndarray:
        if codes.size < _Labels.DIRECT_BELOW:
            return self._names[codes]
        for k, arrays in enumerate(self._sets):
            if _most_references(arrays) <= _UNREFERENCED and self._codes[k].shape == codes.shape:
                changed = np.flatnonzero(codes != self._codes[k])
                arrays[0][changed] = self._names[codes[changed]]
                self._codes[k][changed] = codes[changed]
                return arrays[0]
        labels = self._names[codes]
        if len(self._sets) < _Recycled.KEEP:
            self._sets.append((labels,))
            self._codes.append(codes.copy())
        return labels


class _InfoLabels:
    """The ``phase`` and ``fall_reason`` entries of an info from its output tables, by ``_Labels``."""

    def __init__(self) -> None:
        self._phase, self._fall_reason = _Labels(_PHASE_NAMES), _Labels(_FALL_REASONS)

    def of(self, outputs) -> tuple[np.ndarray, np.ndarray]:
        codes = bt.columns(outputs)[2]
        return self._phase.of(codes[bt.I_MODE]), self._fall_reason.of(codes[bt.I_FALL_REASON])


class _TerminalTables:
    """The output tables and labels of ``final_info``: the ended envs' columns, zeros (``None`` labels) in the
    others, as ``SyncVectorEnv`` fills the entries of envs that did not end.

    A step's tables are copied column by column for the few envs that ended (about 10 of 4096 per step on
    CompassGaitWalk) into recycled zeroed sets (``_Recycled``), each of which remembers the columns it last held
    and clears only those: copying whole tables and labelling every env cost 0.11 ms of a 2 ms step.
    """

    def __init__(self, n: int) -> None:
        self._n = n
        self._sets = _Recycled(self._new_set)

    def _new_set(self) -> tuple[np.ndarray, ...]:
        written = np.zeros(self._n, dtype=bool)  # the columns this set holds
        return (*bt.new_outputs(self._n, np.zeros), _nones(self._n), _nones(self._n), written)

    def of(self, ended: np.ndarray, outputs) -> tuple[np.ndarray, ...]:
        """``(F, B, I, P, phase, fall_reason)`` holding the columns ``ended`` of ``outputs``."""
        F, B, I, P = outputs
        if F.shape[0] != bt.F_TERMS + bt.N_TERMS:  # the generic path's tables: fresh zeros of their shape
            terminal = tuple(np.zeros_like(table) for table in outputs)
            labels = _nones(self._n), _nones(self._n)
        else:
            *terminal, phase, fall_reason, written = self._sets.take()
            labels = phase, fall_reason
            stale = np.flatnonzero(written)
            for table in terminal[:3]:
                table[:, stale] = 0
            terminal[3][stale] = 0.0
            phase[stale] = fall_reason[stale] = None
            written[stale] = False
            written[ended] = True
        for table, copy in zip(outputs[:3], terminal[:3]):
            copy[:, ended] = table[:, ended]
        terminal[3][ended] = P[ended]
        codes = I[:, ended]
        labels[0][ended] = _PHASE_NAMES[codes[bt.I_MODE]]
        labels[1][ended] = _FALL_REASONS[codes[bt.I_FALL_REASON]]
        return (*terminal, *labels)


def _nones(n: int) -> np.ndarray:
    return np.full(n, None, dtype=object)


def _most_references(arrays: tuple[np.ndarray, ...]) -> int:
    """The largest ``sys.getrefcount`` among ``arrays`` (their tuple's reference included)."""
    return max(sys.getrefcount(array) for array in arrays)


# What _most_references reports for arrays that only their tuple holds (the count varies across Python versions).
_UNREFERENCED = _most_references((np.empty(1), np.empty(1)))


def _masked(info: dict[str, Any], present: np.ndarray) -> dict[str, Any]:
    """``info`` (arrays over all the envs) as a Gymnasium vector-env info dict: each key with its ``_key`` mask
    ``present`` (each its own array, as SyncVectorEnv gives them: the rows of one copy)."""
    infos: dict[str, Any] = {}
    masks = np.repeat(present[None, :], len(info), axis=0)  # one copy, a row each: ~20 copies cost 20-40 us
    for (key, value), mask in zip(info.items(), masks):
        infos[key] = value
        infos["_" + key] = mask
    return infos

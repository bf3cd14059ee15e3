"""The analytic compass-gait walker with feet as a Gymnasium environment, for any task of ``biped_envs.tasks``.

The pieces an env builds around the physics (the start state from a task's ``Start``, the ``info`` contract of
docs/conventions.md) are module functions that take one walker array or a batch of them, so that the batched env
(``biped_envs.vector``) reports exactly what this env reports.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from biped_envs.envs.arguments import (check_image_size, check_task_instance_kwargs, check_task_kwargs, checked_action,
                                       rate_limit)
from biped_envs.envs.rendering import SCREEN_HEIGHT, SCREEN_WIDTH, WalkerRenderer
from biped_envs.models import walker as wk
from biped_envs.models import batch as bt
from biped_envs.models.batch import HIP_VX, HIP_X, N_OBS, N_READOUT, ZMP, ZMP_IN_SUPPORT, walker_readout
from biped_envs.models.compass_gait import (
    BETA,
    N_INPUT,
    TH_ST,
    TH_SW,
    U_HIP,
    U_PUSH_X,
    U_TRAILING_ANKLE,
    WORK,
    ankle_kinematics,
)
from biped_envs.models.params import CompassGaitParams, check_range
from biped_envs.models.integrator import n_substeps
from biped_envs.tasks import EpisodeSummary, Start, StepOutcome, Task, make_task, validated_gait_state

# The RK8 substep: 0.01 s keeps the energy error near 1e-13 per step (docs/physics.md); shorter control steps use
# a single shorter substep.
MAX_SUBSTEP = 0.01
PHASE_NAMES = ("single", "double", "double", "single", "single")  # by walker mode
# Object arrays, so that indexing with a walker's code gives its string and with a batch of codes an array of them.
_PHASE_NAMES = np.array(PHASE_NAMES, dtype=object)
_FALL_REASONS = np.array(wk.FALL_REASONS, dtype=object)
# The rates in the observation (θ̇_st, θ̇_sw, β̇), which a step that diverged leaves beyond ``rates_limit``.
OBS_DTH_ST, OBS_DTH_SW, OBS_DBETA = 2, 3, 5


# The feet's entries of the info and their rows of the output tables (``batch.foot_outputs``).
FOOT_INFO = {"slip_distance": bt.F_SLIP_DISTANCE, "slip_velocity": bt.F_SLIP_VELOCITY,
             "stance_foot_pitch": bt.F_STANCE_FOOT_PITCH, "rear_foot_pitch": bt.F_REAR_FOOT_PITCH,
             "friction_work": bt.F_FRICTION_WORK}


def start_arrays(start: Start) -> tuple[np.ndarray, np.ndarray, bool]:
    """A task's ``Start`` of one env or a batch as the arguments of ``batch.start_walker_row`` for each env:
    ``(gait (m, 4), half_angle (m,), from_gait)``, one row per env (``m`` = 1 for one env)."""
    if start.gait_state is not None:
        gait = np.ascontiguousarray(np.asarray(start.gait_state, dtype=np.float64).reshape(-1, 4))
        return gait, np.zeros(gait.shape[0]), True
    half_angle = np.ascontiguousarray(np.asarray(start.rest_half_angle, dtype=np.float64).reshape(-1))
    return np.zeros((half_angle.shape[0], 4)), half_angle, False


def initial_walker_state(start: Start) -> np.ndarray:
    """The walker array (``(N_WALKER,)``, or ``(n, N_WALKER)`` for a batch ``Start``) an episode begins from
    (``batch.start_walker_row``).

    A gait state with zero rates and θ_sw = −θ_st is standing still on both feet.
    """
    gait, half_angle, from_gait = start_arrays(start)
    state = np.empty((gait.shape[0], wk.N_WALKER))
    for k in range(gait.shape[0]):
        bt.start_walker_row(state[k], gait[k], half_angle[k], from_gait)
    if start.gait_state is not None:
        single = np.ndim(start.gait_state) == 1
    else:
        single = np.ndim(start.rest_half_angle) == 0
    return state[0] if single else state


def validated_start_state(init_state, params: CompassGaitParams) -> np.ndarray:
    """``tasks.validated_gait_state`` of ``init_state``, refusing too the one start the walker cannot be simulated
    from: standing at rest on both feet (both rates zero, θ_sw = −θ_st) with the ankles together. The two-foot
    statics (``compass_gait.rest_reactions``) divide by L sin(θ_st − θ_sw) = −L sin 2θ_st, which is zero there
    (θ_st = 0; or it underflows): the load cannot be shared between two feet at one point. Every other state a
    validated gait state can hold is a single-support state (or a stance with the feet apart) that the kernels
    integrate (tests/test_validation.py tries a grid of them, feet together and crossed, rates zero and tiny)."""
    state = validated_gait_state(init_state)
    theta, rates_zero = state[0], state[2] == 0.0 and state[3] == 0.0
    # The kernel's determinant L (sin θ_st cos θ_sw − cos θ_st sin θ_sw) at θ_sw = −θ_st, in its rounding.
    if rates_zero and state[1] == -theta and params.leg_length * (2.0 * (math.sin(theta) * math.cos(theta))) == 0.0:
        raise ValueError("init_state stands at rest on both feet (zero rates, θ_sw = −θ_st) with the feet "
                         f"together: θ_st must be non-zero (the feet apart), got {init_state!r}")
    return state


def rates_limit(dt: float) -> float:
    """The largest leg or foot rate (rad/s) that a control step ``dt`` resolves (``arguments.rate_limit`` of its
    RK8 substep): a step that ends faster has diverged."""
    return rate_limit(dt / n_substeps.py_func(dt, MAX_SUBSTEP))


def diverge(state: np.ndarray, before: np.ndarray) -> None:
    """Put the walker array ``state`` back to ``before`` (its state when the step began), fallen with reason
    ``"diverged"``: the step that left the physical states ends the episode where the walker last was, as the
    integrator does when its own numbers stop being finite (``integrator.integrate_prepared``). Scored as a fall in
    place: no progress, no work."""
    state[:] = before
    state[wk.MODE] = wk.FALLEN
    state[wk.FALL_REASON] = wk.FELL_DIVERGED
    state[wk.HEEL_STRUCK] = state[wk.SLIPPED] = 0.0


def _columns(array: np.ndarray):
    """The entries of a walker array as numbers (1-D), or its columns as arrays over the envs (2-D)."""
    return array.tolist() if array.ndim == 1 else array.T


def _own(value):
    """A value of its own: a batch's columns are views of the walker arrays, which the next step overwrites."""
    return value.copy() if isinstance(value, np.ndarray) else value


def _codes(value):
    """A stored integer code (mode, fall reason, count) as an int, or an integer array for a batch."""
    return value.astype(np.intp) if isinstance(value, np.ndarray) else int(value)


def _select(condition, if_true, if_false):
    return np.where(condition, if_true, if_false) if isinstance(condition, np.ndarray) else (
        if_true if condition else if_false)


def cost_of_transport(work, distance, weight: float):
    """Mechanical cost of transport: positive work / (``weight`` × distance); 0 before any work, inf for work
    without travel. Numbers or arrays."""
    travelled = distance > 0.0
    per_distance = work / (weight * _select(travelled, distance, 1.0))
    return _select(travelled, per_distance, _select(work == 0.0, 0.0, math.inf))


def walker_info(task: Task, params: CompassGaitParams, state: np.ndarray, readout: np.ndarray, start_x, duration,
                terms: dict) -> dict[str, Any]:
    """The ``info`` contract (docs/conventions.md) of one walker or a batch.

    ``state`` is a walker array and ``readout`` its ``biped_envs.models.batch`` readout, both 1-D (the values are
    numbers) or 2-D over ``n`` envs (the values are arrays of ``n``, as a Gymnasium vector env returns them);
    ``start_x`` is the hip position at reset, ``duration`` the episode time, ``terms`` the task's reward terms.
    """
    s, r = _columns(state), _columns(readout)
    mode = _codes(s[wk.MODE])
    distance = r[HIP_X] - start_x
    work = _own(s[WORK])
    info = {
        "x_position": _own(r[HIP_X]),
        "x_velocity": _own(r[HIP_VX]),
        "distance": distance,
        "steps_taken": _codes(s[wk.STEPS]),
        "heel_strike": s[wk.HEEL_STRUCK] != 0.0,
        "post_impact_state": state[..., wk.POST_IMPACT:wk.POST_IMPACT + 4].copy(),
        "phase": _PHASE_NAMES[mode],
        "zmp": _own(r[ZMP]),
        "zmp_in_support": r[ZMP_IN_SUPPORT] != 0.0,
        "slip": s[wk.SLIPPED] != 0.0,
        "fallen": mode == wk.FALLEN,
        "fall_reason": _FALL_REASONS[_codes(s[wk.FALL_REASON])],
        "positive_work": work,
        "cot": cost_of_transport(work, distance, task.weight_length / params.leg_length),
    }
    f = np.zeros((bt.F_TERMS,) + state.shape[:-1])  # a column of the output tables per walker
    if state.ndim == 1:
        bt.foot_outputs(state, f)
    else:
        for k in range(state.shape[0]):
            bt.foot_outputs(state[k], f[:, k])
    for name, row in FOOT_INFO.items():
        info[name] = f[row].item() if state.ndim == 1 else f[row]
    for name, value in terms.items():
        info["reward_" + name] = value
    # Every step says whether the episode would count as a success if it ended now, so that the value read at the
    # last step (as SB3's EvalCallback does) is right whether the episode terminated or was truncated.
    summary = EpisodeSummary(fallen=info["fallen"], steps_taken=info["steps_taken"], at_rest=mode == wk.REST,
                             distance=distance, duration=duration)
    info["is_success"] = task.is_success(summary)
    return info


def info_from_outputs(outputs, term_names, names=None) -> dict[str, Any]:
    """The ``info`` of ``walker_info`` from the output tables of ``batch.env_outputs_row`` (``batch.new_outputs``):
    1-D for one env (plain Python values), 2-D for a batch (arrays over its envs, views of the tables). With
    ``term_names`` (``task.kernel_term_names()``) it carries the reward terms, else not (at a reset). ``names``:
    the ``phase`` and ``fall_reason`` entries if already made (a batch's object arrays cost more than the rest)."""
    F, B, I, P = bt.columns(outputs)
    f, b, i = (F.tolist(), B.tolist(), I.tolist()) if F.ndim == 1 else (F, B, I)
    phase, fall_reason = names or (_PHASE_NAMES[i[bt.I_MODE]], _FALL_REASONS[i[bt.I_FALL_REASON]])
    info = {
        "x_position": f[bt.F_X_POSITION],
        "x_velocity": f[bt.F_X_VELOCITY],
        "distance": f[bt.F_DISTANCE],
        "steps_taken": i[bt.I_STEPS],
        "heel_strike": b[bt.B_HEEL_STRIKE],
        "post_impact_state": P,
        "phase": phase,
        "zmp": f[bt.F_ZMP],
        "zmp_in_support": b[bt.B_ZMP_IN_SUPPORT],
        "slip": b[bt.B_SLIP],
        "fallen": b[bt.B_FALLEN],
        "fall_reason": fall_reason,
        "positive_work": f[bt.F_POSITIVE_WORK],
        "cot": f[bt.F_COT],
    }
    for name, row in FOOT_INFO.items():
        info[name] = f[row]
    for k, name in enumerate(term_names):
        info["reward_" + name] = f[bt.F_TERMS + k]
    info["is_success"] = b[bt.B_SUCCESS]
    return info


class CompassGaitEnv(gym.Env):
    """
    ## Description
    The compass-gait biped of *A Rule Based Biped Dynamic Walking* (ch. 3.4–6): two straight legs joined at the
    hip, point masses ``hip_mass`` at the hip and ``leg_mass`` on each leg ``leg_com`` from its foot, and massless
    flat feet ``foot_length`` long with the ankle at ground level. The dynamics are analytic and hybrid: single
    support (2 degrees of freedom), the four-bar double support of ch. 6 when the rear heel rises (integrated with
    Lagrange multipliers and Baumgarte stabilisation), and standing at rest on two flat feet. Heel strikes are
    plastic impacts located exactly inside the control step by root finding (thesis eq. 3.16–3.17). Conventions:
    ``docs/conventions.md``. The task (``Passive``, ``Walk``, ``Start``, ``Recover``) sets the slope, the start,
    the disturbances, the reward and success; see ``biped_envs.tasks``.

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, torques normalised by their limits (values outside [-1, 1] saturate at them).
    Torques act on legs, positive in the sense in which leg angles grow (an ankle push-off is negative).

    | Num | Action | Limit (N·m) |
    |-----|--------|-------------|
    | 0 | hip torque on the swing (trailing) leg, reaction on the stance leg | ``max_hip_torque`` |
    | 1 | stance (leading) ankle torque on the stance leg | ``max_ankle_torque`` |
    | 2 | trailing ankle torque on the trailing leg (acts only in double support) | ``max_ankle_torque`` |

    ## Observation Space
    ``Box(-inf, inf, (8,), float64)``:

    | Num | Observation | Unit |
    |-----|-------------|------|
    | 0 | θ_st, stance (leading) leg angle from the ground normal | rad |
    | 1 | θ_sw, swing (trailing) leg angle | rad |
    | 2 | θ̇_st | rad/s |
    | 3 | θ̇_sw | rad/s |
    | 4 | β, rear foot pitch about its toe (heel raised > 0; double support), or the rolling stance foot's | rad |
    | 5 | β̇ | rad/s |
    | 6 | 1 in double support (both feet down), else 0 | – |
    | 7 | 1 while the rear heel is raised (four-bar push-off), else 0 | – |

    ## Rewards
    The task's terms (``biped_envs.tasks``), each in ``info`` as ``reward_<term>``: ``forward`` (Passive) or
    ``speed`` (level ground), ``alive``, ``energy`` (positive actuator work) and ``ctrl``. From v1 there is no alive
    bonus: standing still earns 0, and the return grows with the distance walked (up to the target speed).

    ## Starting State
    The task's start: a post-impact single-support state with uniform noise of ``reset_noise_scale``, or (Start)
    standing still on both feet with a random stance width. ``init_state`` (kwarg or ``reset(options=...)``) starts
    exactly at that post-impact state ``(θ_st, θ_sw, θ̇_st, θ̇_sw)`` without noise; with both rates zero and
    θ_sw = −θ_st the walker stands at rest on both feet.

    ## Episode End
    Terminated when the walker falls: the hip reaches the ground, a stance foot lifts off, a contact leaves its
    friction cone (|F_x| > μs F_y), the centre of pressure would leave a foot (the ankle torque cannot be held), or
    the state stops being a solution of the dynamics (``"diverged"``: not finite, or a rate beyond half a turn per
    RK8 substep, or a reward that is not finite; that step returns the state the walker was in when it began);
    ``info["fall_reason"]`` says which. With ``foot_contact="slide_and_roll"`` (opt-in, still being completed:
    issue 15) the single-support stance foot instead slides (Coulomb friction μd F_y, sticking again when the slip
    velocity returns to zero inside the static cone) and rolls on its toe or heel (landing flat again with a
    plastic impact), and the four-bar's front foot slides, so that there only the hip reaching the ground, a
    lift-off or a diverged state end the episode (``biped_envs.models.walker``); the rest of double support keeps
    the rigid contact's limits. Every step's
    observation and reward are finite. Truncated by ``TimeLimit`` (``max_episode_steps`` of the registration).

    ## Info
    The contract of docs/conventions.md, and the feet: ``slip`` (a contact left its cone: rigid; a foot slid
    during the step: slide_and_roll), ``slip_distance`` (m slid since reset), ``slip_velocity`` (the stance
    foot's, m/s), ``stance_foot_pitch`` (rad, heel raised > 0, rolling in single support), ``rear_foot_pitch``
    (rad, the four-bar's rear foot), ``friction_work`` (J dissipated by sliding since reset). While the stance foot
    rolls, observation entries 4 and 5 are its pitch and pitch rate (entries 6 and 7 are 0 there).

    ## Arguments
    | Parameter | Default | Description |
    |-----------|---------|-------------|
    | ``task`` | ``"Walk"`` | ``"Passive"``, ``"Walk"``, ``"Start"``, ``"Recover"`` |
    | ``slope`` | task's (3° Passive, else 0) | ground slope γ (rad), downhill positive |
    | ``init_state`` | ``None`` | exact post-impact start state |
    | ``hip_mass`` / ``leg_mass`` | 10 / 5 | kg |
    | ``leg_length`` / ``leg_com`` | 1.0 / 0.5 | m; ``leg_com`` = a, from the foot |
    | ``gravity`` | 9.81 | m/s² |
    | ``foot_length`` / ``ankle_from_heel`` | 0.30 / middle | m |
    | ``static_friction`` / ``dynamic_friction`` | 0.8 / 0.76 | μs, μd (Table 6.1); μd <= μs, default 0.95 μs |
    | ``friction`` | ``None`` | one coefficient for both (μs = μd); not with the two above |
    | ``foot_contact`` | ``"rigid"`` | ``"rigid"`` or ``"slide_and_roll"`` (see Episode End) |
    | ``dt`` | 0.01 | control step (s) |
    | ``max_hip_torque`` / ``max_ankle_torque`` | 30 / 30 | N·m |
    | ``render_mode`` | ``None`` | ``"rgb_array"`` or ``"human"`` |
    | ``width`` / ``height`` | 600 / 400 | rendered image size (pixels) |
    | ``**task_kwargs`` | | the task's parameters (``reward_version``, ``target_speed``, ``push_force_range``, ...) |

    ## Version History
    * v1: rewards that order episodes as success does (the tasks' ``reward_version`` 1): no alive bonus, so that
      standing still (0) earns no more than a start that walks a few steps and falls, and a success the most;
      ``Start`` also asks for ``Walk``'s mean speed (half the target). Dynamics unchanged (rigid feet; sliding
      and rolling feet are the opt-in ``foot_contact="slide_and_roll"`` until they cover all of double support).
      Agents trained on v0 still load and run on v0, which stays registered with its rewards.
    * Both versions, this release: a fix of the start from rest (a rear-ankle push that put the rear centre of
      pressure past the toe while unloading the front foot left the walker standing still, counting heel strikes;
      it now raises the rear heel). Only episodes that hit that frozen state change; the rules' seeded actions
      are the same (``scripts/rule_action_hash.py``).
    * v0: initial version: an alive bonus every control step (standing still returns 200 on level ground).
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    def __init__(self, task: str | Task = "Walk", slope: float | None = None, init_state=None,
                 hip_mass: float = 10.0, leg_mass: float = 5.0, leg_length: float = 1.0, leg_com: float = 0.5,
                 gravity: float = 9.81, foot_length: float = 0.30, ankle_from_heel: float | None = None,
                 friction: float | None = None, static_friction: float | None = None,
                 dynamic_friction: float | None = None, foot_contact: str = "rigid", dt: float = 0.01,
                 max_hip_torque: float = 30.0, max_ankle_torque: float = 30.0, render_mode: str | None = None,
                 width: int = SCREEN_WIDTH, height: int = SCREEN_HEIGHT, **task_kwargs: Any) -> None:
        check_task_kwargs(type(self), task, task_kwargs)
        self.task = task if isinstance(task, Task) else make_task(task, **task_kwargs)
        check_task_instance_kwargs(task, task_kwargs)
        slope = self.task.default_slope if slope is None else slope
        self.params = CompassGaitParams(hip_mass=hip_mass, leg_mass=leg_mass, leg_length=leg_length,
                                        leg_com=leg_com, gravity=gravity, slope=slope, foot_length=foot_length,
                                        ankle_from_heel=ankle_from_heel, friction=friction,
                                        static_friction=static_friction, dynamic_friction=dynamic_friction,
                                        foot_contact=foot_contact)
        self.task.weight_length = self.params.total_mass * gravity * leg_length
        self.dt = check_range("dt", dt, 0.0, 0.1, low_open=True)
        hip_limit = check_range("max_hip_torque", max_hip_torque, 0.0, 1e4)
        ankle_limit = check_range("max_ankle_torque", max_ankle_torque, 0.0, 1e4)
        self._init_state = None if init_state is None else validated_start_state(init_state, self.params)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, "
                             f"got {render_mode!r}")
        self.render_mode = render_mode
        self.width, self.height = check_image_size(width, height)
        self._max_rate = rates_limit(self.dt)
        self.metadata = {**self.metadata, "render_fps": int(round(1.0 / self.dt))}

        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(8,), dtype=np.float64)
        self._p = self.params.as_array()
        self._u = np.zeros(N_INPUT)
        self._torque_scale = np.array([hip_limit, ankle_limit, ankle_limit])
        self._state = wk.new_walker_state()
        self._state_before = self._state.copy()
        self._readout = np.zeros(N_READOUT)
        self._time = 0.0
        self._start_x = 0.0
        self._renderer: WalkerRenderer | None = None

    # --- Gymnasium API ----------------------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        init_state = self._init_state
        if options is not None and options.get("init_state") is not None:
            init_state = validated_start_state(options["init_state"], self.params)
        start = Start(gait_state=init_state) if init_state is not None else self.task.sample_start(self.np_random)
        self._state = initial_walker_state(start)
        self.task.reset_disturbances(self.np_random)
        self._u[:] = 0.0
        self._time = 0.0
        walker_readout(self._state, self._u, self._p, self._readout)
        self._start_x = self._readout[HIP_X]
        if self.render_mode == "human":
            self.render()
        coefficients = self.task.kernel_coefficients()
        if coefficients is not None:
            return self._observation(), self._kernel_outputs(coefficients, self._u[:3], 0.0, 0.0, False)[1]
        return self._observation(), self._info({})

    def step(self, action):
        action = checked_action(action, (3,))
        s, u = self._state, self._u
        u[U_HIP:U_TRAILING_ANKLE + 1] = action * self._torque_scale
        u[U_PUSH_X] = self.task.push_force(self._time, self.np_random)
        x_before, work_before = self._readout[HIP_X], s[WORK]
        self._state_before[:] = s
        wk.walker_step(s, u, self._p, self.dt, MAX_SUBSTEP)
        if s[wk.HEEL_STRUCK] and s[wk.MODE] == wk.SINGLE and self.task.stop_at_heel_strike(self.np_random):
            wk.come_to_rest(s)
        self._time += self.dt
        walker_readout(s, u, self._p, self._readout)
        reward, info = self._step_outputs(action, x_before, work_before)
        r, limit = self._readout, self._max_rate
        if not (math.isfinite(reward) and -limit <= r[OBS_DTH_ST] <= limit and -limit <= r[OBS_DTH_SW] <= limit
                and -limit <= r[OBS_DBETA] <= limit):
            diverge(s, self._state_before)  # this step left the states the integrator resolves
            walker_readout(s, u, self._p, self._readout)
            reward, info = self._step_outputs(action, x_before, work_before)
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, info["fallen"], False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to gym.make")
            return None
        if self._renderer is None:
            self._renderer = WalkerRenderer(self.render_mode, self.metadata["render_fps"], self.width, self.height)
        s, L = self._state, self.params.leg_length
        stance_ankle = np.array([s[wk.STANCE_X], 0.0])
        pitch = 0.0
        if s[wk.MODE] == wk.MOVING:  # the sliding or rolling stance foot: its ankle has moved
            stance_ankle += ankle_kinematics(s, self._p)[:2]
            pitch = s[BETA]
        hip = stance_ankle + L * np.array([math.sin(s[TH_ST]), math.cos(s[TH_ST])])
        swing_ankle = hip - L * np.array([math.sin(s[TH_SW]), math.cos(s[TH_SW])])
        heel, toe = self.params.ankle_from_heel, self.params.toe_length
        along = np.array([math.cos(pitch), -math.sin(pitch)])  # heel to toe
        stance_foot = (stance_ankle - heel * along, stance_ankle + toe * along)
        if s[wk.MODE] == wk.PUSH_OFF:  # the rear foot pitched about its toe
            toe_point = np.array([s[wk.STANCE_X] + s[wk.TOE_X], 0.0])
            direction = np.array([-math.cos(s[BETA]), math.sin(s[BETA])])
            swing_foot = (toe_point + self.params.foot_length * direction, toe_point)
        else:
            swing_foot = (swing_ankle - [heel, 0.0], swing_ankle + [toe, 0.0])
        stance_leg = int(s[wk.STANCE_LEG])
        ankles = [None, None]
        feet = [None, None]
        ankles[stance_leg], ankles[1 - stance_leg] = stance_ankle, swing_ankle
        feet[stance_leg], feet[1 - stance_leg] = stance_foot, swing_foot
        zmp = self._readout[ZMP]
        return self._renderer.draw(self.params.slope, hip, tuple(ankles), tuple(feet), stance_leg, zmp,
                                   s[wk.STANCE_X])

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- helpers ----------------------------------------------------------------------------------------------
    @property
    def torque_limits(self) -> np.ndarray:
        """Torque (N·m) of each action entry at ±1: hip, stance ankle, trailing ankle."""
        return self._torque_scale.copy()

    @property
    def state(self) -> np.ndarray:
        """The complete walker array (see ``biped_envs.models.walker``), a copy."""
        return self._state.copy()

    def episode_summary(self) -> EpisodeSummary:
        s = self._state
        return EpisodeSummary(fallen=bool(s[wk.MODE] == wk.FALLEN), steps_taken=int(s[wk.STEPS]),
                              at_rest=bool(s[wk.MODE] == wk.REST), distance=self._readout[HIP_X] - self._start_x,
                              duration=self._time)

    def _observation(self) -> np.ndarray:
        return self._readout[:N_OBS].copy()

    def _kernel_outputs(self, coefficients, action, x_before, work_before, stepped: bool):
        """(reward, info) of the step just made (``stepped``) or of the reset, from ``batch.env_outputs_row``."""
        outputs = bt.new_outputs(None)
        bt.env_outputs_row(self._state, self._readout, action, x_before, work_before, self._time, self._start_x,
                           stepped, coefficients, self._p, self.dt, *outputs)
        names = self.task.kernel_term_names() if stepped else ()
        return float(outputs[0][bt.F_REWARD]), info_from_outputs(outputs, names)

    def _step_outputs(self, action, x_before, work_before) -> tuple[float, dict[str, Any]]:
        """(reward, info) of the step just made, by the kernel (the built-in tasks: the batched env's function) or
        by the task's methods."""
        coefficients = self.task.kernel_coefficients()
        if coefficients is not None:
            return self._kernel_outputs(coefficients, action, x_before, work_before, True)
        s = self._state
        fallen = bool(s[wk.MODE] == wk.FALLEN)
        outcome = StepOutcome(dx=self._readout[HIP_X] - x_before, dt=self.dt, positive_work=s[WORK] - work_before,
                              action=action, fallen=fallen)
        terms = self.task.reward_terms(outcome)
        return float(sum(terms.values())), self._info(terms)

    def _info(self, terms: dict[str, float]) -> dict[str, Any]:
        info = walker_info(self.task, self.params, self._state, self._readout, self._start_x, self._time, terms)
        # Plain Python numbers, as the contract's types say (the task's numpy scalars would not serialise as JSON).
        for name in terms:
            info["reward_" + name] = float(info["reward_" + name])
        info["is_success"] = bool(info["is_success"])
        return info

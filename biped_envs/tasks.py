"""What a task is, independent of the walker: how episodes start, what disturbs them, reward, and success.

Four tasks, shared by the analytic and the MuJoCo walkers:

| task | ground | start | disturbances | success |
| --- | --- | --- | --- | --- |
| ``Passive`` | 3° slope | the thesis' passive initial condition (ch. 3.5) + noise | none | no fall, ≥ ``min_steps`` steps, still walking |
| ``Walk`` | level | a walking post-impact state (the virtual-slope gait of ch. 4.2.1) + noise | none | same, and mean speed ≥ half the target |
| ``Start`` | level | standing still on both feet, random stance width | none | as ``Passive`` (``reward_version`` 1: as ``Walk``) |
| ``Recover`` | level | as ``Walk`` | horizontal pushes on the hip, occasional full stops | no fall, ≥ ``min_steps`` steps, still walking |

"Still walking" means the walker is not standing at rest when the episode ends. A full stop (``Recover``) brings the
walker to rest on both feet at a heel strike, the situation ``Start`` begins from, so the policy must restart it.

Reward terms (each reported in ``info`` as ``reward_<term>``):
- ``forward`` (``Passive``): ``forward_reward_weight · Δx / dt``, the hip's mean speed over the control step;
- ``speed`` (the level-ground tasks): ``speed_reward_weight · max(−1, 1 − |Δx/dt − v*| / v*)``, v* =
  ``target_speed``: 1 at the target speed, 0 standing still or at twice the target;
- ``alive``: ``healthy_reward`` per control step while not fallen (``reward_version`` 0: 1 on ``Passive``, 0.2 on
  level ground; 1: none);
- ``energy``: ``−energy_cost_weight · ΔW⁺ / (m_total g L)``, the positive actuator work of the step, made
  dimensionless (its sum over an episode is a cost of transport times the distance in leg lengths);
- ``ctrl``: ``−ctrl_cost_weight · ‖a‖²`` on the normalised action.

Versions (``reward_version``; the IDs ``-v0`` set 0, ``-v1`` set 1):
- 0: as above, with the alive bonus: standing still earns it every step (200 per 10 s episode on level ground),
  more than a start that walks a few steps and falls; ``Start`` asks for no mean speed.
- 1: progress pays, time does not. No alive bonus by default: the return is the progress term less energy and
  control, the distance walked per ``dt`` on ``Passive`` (Gymnasium Walker2d's ``forward_reward``) and per ``v*·dt``
  on level ground up to the target speed (capped there, as dm_control walker's ``move`` reward is at its
  ``move_speed``). Standing still earns 0, a walk that falls after a few steps what those steps covered, a successful
  episode more. (Walker2d's ``healthy_reward`` and dm_control's ``stand`` factor pay for staying up, which makes
  standing a local optimum of a task whose success is walking.) ``Start`` also asks for ``Walk``'s mean speed.
  Measurements: docs/rewards.md.

One env or many: every method serves the single env (``CompassGaitEnv``) and the batched one
(``biped_envs.vector.CompassGaitVectorEnv``), so the task logic exists once. Where a method takes ``rng`` it is
either one ``numpy.random.Generator`` (one env: the results are numbers) or a sequence of them, one per env (the
results are arrays over those envs). Each env draws from its own generator in the same order either way, which is
what makes env ``i`` of a batch seeded with ``s`` replay ``gym.make`` seeded with ``s + i``. ``StepOutcome`` and
``EpisodeSummary`` likewise hold numbers or arrays of ``n`` envs, and the reward terms and success come back in kind.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from biped_envs.models.params import check_integer, check_pair, check_range
from biped_envs.models.rewards import (
    K_CTRL_WEIGHT,
    K_ENERGY_WEIGHT,
    K_HEALTHY,
    K_MIN_STEPS,
    K_PROGRESS,
    K_PROGRESS_WEIGHT,
    K_SPEED_SUCCESS,
    K_TARGET_SPEED,
    K_WEIGHT_LENGTH,
    N_KERNEL_COEFFICIENTS,
    PROGRESS_FORWARD,
    PROGRESS_SPEED,
)

# Thesis ch. 3.5: the passive walker's initial condition (θ_st, θ_sw, θ̇_st, θ̇_sw) on a 3° slope.
THESIS_PASSIVE_STATE = (-0.2720, 0.2720, 1.09, 0.30)
# Thesis ch. 4.2.1: the virtual-slope (4°) walker's initial condition on level ground.
THESIS_VIRTUAL_SLOPE_STATE = (-0.2989, 0.2989, 1.1413, 0.2167)


Rng = np.random.Generator | Sequence[np.random.Generator]
#: The task versions (``Task.reward_version``, module docstring).
REWARD_VERSIONS = (0, 1)


def _generators(rng: Rng) -> tuple[Sequence[np.random.Generator], bool]:
    """The per-env generators of ``rng`` and whether it was a single one (results are then numbers)."""
    if isinstance(rng, np.random.Generator):
        return (rng,), True
    return rng, False


def uniform_draws(generators: Sequence[np.random.Generator], low: float, high: float, size: int) -> np.ndarray:
    """``[g.uniform(low, high, size) for g in generators]`` as a ``(len(generators), size)`` array, the same
    doubles at about half the cost per generator: numpy's ``uniform`` is ``low + (high - low) * random()``, and a
    batch's autoresets make one such draw per env (tests/test_analytic_envs.py holds them equal bit for bit)."""
    width = high - low
    return np.array([g.random(size) for g in generators]).reshape(len(generators), size) * width + low


def validated_gait_state(init_state) -> np.ndarray:
    """A start state ``(θ_st, θ_sw, θ̇_st, θ̇_sw)`` as a float array, or a ValueError saying what is wrong."""
    try:
        state = np.asarray(init_state)
    except ValueError:  # a ragged nesting
        state = np.asarray(None)
    if state.dtype.kind not in "iuf" or state.shape != (4,) or not np.all(np.isfinite(state)):
        raise ValueError(f"init_state must be 4 finite numbers (θ_st, θ_sw, θ̇_st, θ̇_sw), got {init_state!r}")
    state = state.astype(np.float64)
    if np.any(np.abs(state[:2]) >= math.pi / 2):
        raise ValueError(f"init_state leg angles must lie in (-π/2, π/2), got {state[:2]}")
    return state


@dataclass(frozen=True)
class Start:
    """How an episode begins: a single-support post-impact ``gait_state`` ``(4,)``, or standing at rest
    (``rest_half_angle``, the angle of each leg from the normal, feet flat). For a batch of envs ``(n, 4)`` and
    ``(n,)``."""

    gait_state: np.ndarray | None = None
    rest_half_angle: float | np.ndarray | None = None


@dataclass
class StepOutcome:
    """What the walker did in one control step, as the task needs it (numbers, or arrays over envs)."""

    dx: float | np.ndarray  # hip travel along the ground during the step (m)
    dt: float
    positive_work: float | np.ndarray  # actuator positive work during the step (J)
    action: np.ndarray  # (3,), or (n, 3)
    fallen: bool | np.ndarray


@dataclass
class EpisodeSummary:
    """The episode so far (numbers, or arrays over envs)."""

    fallen: bool | np.ndarray
    steps_taken: int | np.ndarray
    at_rest: bool | np.ndarray
    distance: float | np.ndarray
    duration: float | np.ndarray


@dataclass
class Task:
    """Base task. Subclasses set the reset distribution, disturbances and reward; the constructor validates."""

    name: str = "task"
    default_slope: float = 0.0
    min_steps: int = 5
    reward_version: int = 0
    healthy_reward: float | None = None  # None: the version's (module docstring)
    ctrl_cost_weight: float = 1e-3
    energy_cost_weight: float = 1.0
    reset_noise_scale: float = 0.01
    weight_length: float = field(default=1.0, repr=False)  # m_total · g · L, set by the env (J)

    #: ``reward_version`` 0's alive bonus per control step (version 1 has none).
    v0_healthy_reward: ClassVar[float] = 1.0

    def __post_init__(self) -> None:
        self.min_steps = check_integer("min_steps", self.min_steps, 0)
        version = check_integer("reward_version", self.reward_version, min(REWARD_VERSIONS), max(REWARD_VERSIONS))
        if version not in REWARD_VERSIONS:
            raise ValueError(f"reward_version must be one of {REWARD_VERSIONS}, got {self.reward_version!r}")
        self.reward_version = version
        if self.healthy_reward is None:
            self.healthy_reward = self.v0_healthy_reward if self.reward_version == 0 else 0.0
        self.healthy_reward = check_range("healthy_reward", self.healthy_reward, -1e3, 1e3)
        self.ctrl_cost_weight = check_range("ctrl_cost_weight", self.ctrl_cost_weight, 0.0, 1e3)
        self.energy_cost_weight = check_range("energy_cost_weight", self.energy_cost_weight, 0.0, 1e3)
        self.reset_noise_scale = check_range("reset_noise_scale", self.reset_noise_scale, 0.0, 0.2)

    # --- episode start -------------------------------------------------------------------------------------
    def sample_start(self, rng: Rng) -> Start:
        raise NotImplementedError

    def _noisy_gait(self, state, rng: Rng) -> Start:
        """A post-impact state with uniform noise, kept symmetric (θ_sw = −θ_st) so both feet are on the ground."""
        generators, single = _generators(rng)
        th, _, dth_st, dth_sw = state
        noise = uniform_draws(generators, -self.reset_noise_scale, self.reset_noise_scale, 3)
        th = th + noise[:, 0]
        gait = np.stack([th, -th, dth_st + noise[:, 1], dth_sw + noise[:, 2]], axis=1)
        return Start(gait_state=gait[0] if single else gait)

    # --- disturbances --------------------------------------------------------------------------------------
    def reset_disturbances(self, rng: Rng, envs: np.ndarray | None = None) -> None:
        """Called at every reset: of every env (``envs`` None, one generator per env), or of the envs ``envs``
        (indices into the batch, one generator each)."""

    def push_force(self, time: float | np.ndarray, rng: Rng) -> float | np.ndarray:
        """Horizontal force on the hip (N) during the control step that starts at ``time`` (each env's own
        episode time)."""
        return 0.0 * time

    def stop_at_heel_strike(self, rng: Rng) -> bool | np.ndarray:
        """Whether to bring the walker to rest at this heel strike (a full stop); ``rng``: the envs that struck."""
        generators, single = _generators(rng)
        stops = np.zeros(len(generators), dtype=bool)
        return bool(stops[0]) if single else stops

    # --- reward and success --------------------------------------------------------------------------------
    def progress_terms(self, outcome: StepOutcome) -> dict[str, float | np.ndarray]:
        raise NotImplementedError

    def reward_terms(self, outcome: StepOutcome) -> dict[str, float | np.ndarray]:
        terms = self.progress_terms(outcome)
        terms["alive"] = self.healthy_reward * np.logical_not(outcome.fallen)
        terms["energy"] = -self.energy_cost_weight * outcome.positive_work / self.weight_length
        terms["ctrl"] = -self.ctrl_cost_weight * np.square(outcome.action).sum(axis=-1)
        return terms

    def is_success(self, summary: EpisodeSummary) -> bool | np.ndarray:
        return (np.logical_not(summary.fallen) & (summary.steps_taken >= self.min_steps)
                & np.logical_not(summary.at_rest))

    @property
    def asks_mean_speed(self) -> bool:
        """Whether success also asks for a mean speed of half ``target_speed`` (level-ground tasks only)."""
        return False

    # --- the same, for kernels -----------------------------------------------------------------------------
    def kernel_coefficients(self) -> np.ndarray | None:
        """This task's reward and success as the numbers (``K_*`` entries) that the kernels of
        ``biped_envs.models.rewards`` evaluate, or None where they do not know them: any class but the four built-in
        tasks (a subclass may redefine its reward), whose envs then call the methods above.

        Read at every step, so that a task parameter changed between steps (a curriculum) takes effect as it does
        in the methods.
        """
        progress = _KERNEL_PROGRESS.get(type(self))
        if progress is None:
            return None
        c = np.zeros(N_KERNEL_COEFFICIENTS)
        c[K_PROGRESS] = progress
        c[K_PROGRESS_WEIGHT] = getattr(self, "forward_reward_weight" if progress == PROGRESS_FORWARD
                                       else "speed_reward_weight")
        c[K_TARGET_SPEED] = getattr(self, "target_speed", 0.0)
        c[K_HEALTHY] = self.healthy_reward
        c[K_ENERGY_WEIGHT] = self.energy_cost_weight
        c[K_CTRL_WEIGHT] = self.ctrl_cost_weight
        c[K_WEIGHT_LENGTH] = self.weight_length
        c[K_MIN_STEPS] = self.min_steps
        c[K_SPEED_SUCCESS] = 1.0 if self.asks_mean_speed else 0.0
        return c

    def kernel_term_names(self) -> tuple[str, ...]:
        """The names of the terms ``kernel_reward_terms`` returns, in its order (that of ``reward_terms``)."""
        progress = _KERNEL_PROGRESS[type(self)]
        return ("forward" if progress == PROGRESS_FORWARD else "speed", "alive", "energy", "ctrl")


@dataclass
class PassiveTask(Task):
    """Walking down a slope; a zero action is exactly the passive walker."""

    name: str = "Passive"
    default_slope: float = math.radians(3.0)
    forward_reward_weight: float = 1.0
    reset_noise_scale: float = 0.005

    def __post_init__(self) -> None:
        super().__post_init__()
        self.forward_reward_weight = check_range("forward_reward_weight", self.forward_reward_weight, 0.0, 1e3)

    def sample_start(self, rng: Rng) -> Start:
        return self._noisy_gait(THESIS_PASSIVE_STATE, rng)

    def progress_terms(self, outcome: StepOutcome) -> dict[str, float | np.ndarray]:
        return {"forward": self.forward_reward_weight * outcome.dx / outcome.dt}


@dataclass
class LevelGroundTask(Task):
    """Shared by the level-ground tasks: a speed-tracking reward."""

    target_speed: float = 0.5
    speed_reward_weight: float = 1.0
    # Small, so that standing pays less than walking; still 200 per episode, more than a start that falls (v1: 0).
    v0_healthy_reward: ClassVar[float] = 0.2

    def __post_init__(self) -> None:
        super().__post_init__()
        self.target_speed = check_range("target_speed", self.target_speed, 0.0, 10.0, low_open=True)
        self.speed_reward_weight = check_range("speed_reward_weight", self.speed_reward_weight, 0.0, 1e3)

    def progress_terms(self, outcome: StepOutcome) -> dict[str, float | np.ndarray]:
        error = np.abs(outcome.dx / outcome.dt - self.target_speed) / self.target_speed
        return {"speed": self.speed_reward_weight * np.maximum(-1.0, 1.0 - error)}

    def is_success(self, summary: EpisodeSummary) -> bool | np.ndarray:
        success = super().is_success(summary)
        if not self.asks_mean_speed:
            return success
        # mean speed distance / duration >= target / 2, multiplied out so that duration 0 (at reset) needs no guard
        return success & (summary.distance >= 0.5 * self.target_speed * summary.duration)


@dataclass
class WalkTask(LevelGroundTask):
    """Level ground, actuated hip and ankles: walk at ``target_speed`` with little energy."""

    name: str = "Walk"

    def sample_start(self, rng: Rng) -> Start:
        return self._noisy_gait(THESIS_VIRTUAL_SLOPE_STATE, rng)

    @property
    def asks_mean_speed(self) -> bool:
        return True


@dataclass
class StartTask(LevelGroundTask):
    """Standing still on both feet (zero kinetic energy, random stance width): start and keep walking."""

    name: str = "Start"
    min_steps: int = 4
    # Narrower than asin(foot_length / 2L) ≈ 0.15 the planar feet would overlap; 0.18 leaves a gap between them.
    stance_half_angle_range: tuple[float, float] = (0.18, 0.32)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.stance_half_angle_range = check_pair("stance_half_angle_range", self.stance_half_angle_range, 0.02, 0.6)

    @property
    def asks_mean_speed(self) -> bool:
        return self.reward_version >= 1

    def sample_start(self, rng: Rng) -> Start:
        generators, single = _generators(rng)
        half_angles = np.array([g.uniform(*self.stance_half_angle_range) for g in generators])
        return Start(rest_half_angle=float(half_angles[0]) if single else half_angles)


@dataclass
class RecoverTask(LevelGroundTask):
    """Walking under random horizontal pushes on the hip and occasional full stops: keep (or restart) walking.

    Pushes arrive at exponentially distributed intervals (mean ``push_interval`` s, none in the first
    ``push_interval`` s), each a constant horizontal force of magnitude uniform in ``push_force_range`` (N), forward
    or backward with equal probability, held for ``push_duration`` s. Each heel strike is a full stop with
    probability ``stop_probability``. The push schedule is per env: arrays over the envs the task serves (one for
    the single env), sized by the full reset.
    """

    name: str = "Recover"
    push_force_range: tuple[float, float] = (20.0, 60.0)
    push_duration: float = 0.1
    push_interval: float = 3.0
    stop_probability: float = 0.05
    _next_push: np.ndarray = field(default_factory=lambda: np.full(1, math.inf), init=False, repr=False)
    _push_end: np.ndarray = field(default_factory=lambda: np.full(1, -math.inf), init=False, repr=False)
    _push: np.ndarray = field(default_factory=lambda: np.zeros(1), init=False, repr=False)

    def __post_init__(self) -> None:
        super().__post_init__()
        self.push_force_range = check_pair("push_force_range", self.push_force_range, 0.0, 1e4)
        self.push_duration = check_range("push_duration", self.push_duration, 0.0, 10.0, low_open=True)
        self.push_interval = check_range("push_interval", self.push_interval, 0.0, 1e4, low_open=True)
        self.stop_probability = check_range("stop_probability", self.stop_probability, 0.0, 1.0)

    def sample_start(self, rng: Rng) -> Start:
        return self._noisy_gait(THESIS_VIRTUAL_SLOPE_STATE, rng)

    def reset_disturbances(self, rng: Rng, envs: np.ndarray | None = None) -> None:
        generators, _ = _generators(rng)
        if envs is None:
            envs = slice(None)
            self._next_push = np.empty(len(generators))
            self._push_end = np.empty(len(generators))
            self._push = np.empty(len(generators))
        self._next_push[envs] = [self.push_interval + g.exponential(self.push_interval) for g in generators]
        self._push_end[envs] = -math.inf
        self._push[envs] = 0.0

    def push_force(self, time: float | np.ndarray, rng: Rng) -> float | np.ndarray:
        if isinstance(rng, np.random.Generator):  # the single env: plain numbers, called every control step
            if time >= self._next_push[0]:
                self._schedule_push(0, rng, time)
            return float(self._push[0]) if time < self._push_end[0] - 1e-12 else 0.0
        for i in np.flatnonzero(time >= self._next_push):
            self._schedule_push(i, rng[i], time[i])
        return np.where(time < self._push_end - 1e-12, self._push, 0.0)

    def _schedule_push(self, env: int, g: np.random.Generator, start: float) -> None:
        """Env ``env``'s next push, from ``start``: direction, magnitude, end, and when the one after it comes."""
        sign = 1.0 if g.random() < 0.5 else -1.0
        self._push[env] = sign * g.uniform(*self.push_force_range)
        self._push_end[env] = start + self.push_duration
        self._next_push[env] = self._push_end[env] + g.exponential(self.push_interval)

    def stop_at_heel_strike(self, rng: Rng) -> bool | np.ndarray:
        generators, single = _generators(rng)
        p = self.stop_probability
        stops = np.array([p > 0.0 and g.random() < p for g in generators], dtype=bool)
        return bool(stops[0]) if single else stops


# The progress term of each task class the kernels know; exact classes only (see kernel_coefficients).
_KERNEL_PROGRESS: dict[type, float] = {
    PassiveTask: PROGRESS_FORWARD,
    WalkTask: PROGRESS_SPEED,
    StartTask: PROGRESS_SPEED,
    RecoverTask: PROGRESS_SPEED,
}


TASKS: dict[str, type[Task]] = {
    "Passive": PassiveTask,
    "Walk": WalkTask,
    "Start": StartTask,
    "Recover": RecoverTask,
}


def make_task(name: str, **kwargs) -> Task:
    """Build a task by name, passing its keyword arguments (validated)."""
    if name not in TASKS:
        raise ValueError(f"task must be one of {sorted(TASKS)}, got {name!r}")
    return TASKS[name](**kwargs)

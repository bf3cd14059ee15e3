"""The step-map analysis of any closed-loop controller on the analytic compass gait (``CompassGaitWalk``).

A controller is anything with stable-baselines3's ``predict`` (a ``rule_baselines`` rule, a trained agent of
``agents.policies``) or None (zero torque: on a slope, the passive walker). The Poincaré section is "just after a
heel strike", ``z = (θ_st, θ̇_st, θ̇_sw)`` with ``θ_sw = −θ_st`` (``biped_envs.analysis``). :func:`analyse` gives:

- the period-one limit cycle, a fixed point of the stride map ``z → P(z)`` (``analysis.env_stepper``: each stride
  is one episode from ``z``, so a controller's memory starts from its episode-start value at every section point;
  exact for memoryless controllers, as both rules and the PPO agents on the analytic walker are), by Newton's
  method after walking towards it;
- the eigenvalues of ``∂P/∂z`` there (central differences of 1e-4), with the change of their moduli when the
  difference step is ten times smaller: the check that the quotient has settled. The env's step map is smooth to
  about 1e-9 only (its events are located to a tolerance), which a step of 1e-6 turns into errors of 1e-3 in the
  moduli; between 1e-5 and 1e-3 they agree to 1e-4;
  The env's controller acts every ``dt`` from the episode's start, so the stride map restarts that clock at each
  heel strike; in one long episode the clock's phase at the heel strikes wanders, and the gait with it, by about
  1e-4 in z;
- the basin of attraction over a grid θ_st × θ̇_st of the section (θ̇_sw at the limit cycle's), in one batched env
  (``analysis.basin_of_attraction``, which carries a controller's memory through the batch);
- the smallest falling perturbations at the limit cycle's section point: a kick to the stance rate θ̇_st, and a
  horizontal push on the hip (the ``Recover`` task's kind of disturbance: a constant force for ``duration`` s) that
  starts at the heel strike, forward and backward, each found by batched scans of the magnitude.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import gymnasium as gym
import numpy as np

from biped_envs import analysis
from biped_envs.models.params import check_range
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE, WalkTask

WALK_ID = "biped_envs/CompassGaitWalk-v0"
#: The section point the limit-cycle search starts from: the 4° virtual-slope gait of the thesis (ch. 4.2.1).
DEFAULT_GUESS = np.array(THESIS_VIRTUAL_SLOPE_STATE)[[0, 2, 3]]
#: The basin grid's axes: post-impact θ_st (rad) and θ̇_st (rad/s).
THETA_RANGE, RATE_RANGE = (-0.45, -0.02), (0.4, 2.0)


@dataclass
class SectionPushTask(WalkTask):
    """``Walk`` with one horizontal push on the hip from the episode's start: ``forces`` (N, one per env of a
    batch, or one number), held for ``duration`` s."""

    name: str = "SectionPush"
    forces: np.ndarray | float = 0.0
    duration: float = 0.1

    def __post_init__(self) -> None:
        super().__post_init__()
        self.duration = check_range("duration", self.duration, 0.0, 10.0, low_open=True)
        self.forces = np.asarray(self.forces, dtype=float) if np.ndim(self.forces) else float(self.forces)
        if not np.all(np.abs(self.forces) <= 1e4):
            raise ValueError(f"forces must lie in [-1e4, 1e4] N, got {self.forces!r}")

    def push_force(self, time, rng):
        force = np.where(np.asarray(time) < self.duration - 1e-12, self.forces, 0.0)
        return float(force) if np.ndim(time) == 0 else force


@dataclass
class StepMapResult:
    """What :func:`analyse` found for one controller (``fixed`` None: no period-one gait, nothing else measured)."""

    label: str
    fixed: analysis.FixedPoint | None
    eigenvalue_step_change: float = math.nan  # max change of the |eigenvalues| with a 10× larger difference step
    basin: np.ndarray | None = field(default=None, repr=False)  # bool, rows θ_st, columns θ̇_st
    theta: np.ndarray | None = field(default=None, repr=False)
    rate: np.ndarray | None = field(default=None, repr=False)
    kick: tuple[float, float] = (math.nan, math.nan)  # smallest falling θ̇_st change (rad/s): forward, backward
    push: tuple[float, float] = (math.nan, math.nan)  # smallest falling hip push (N): forward, backward
    push_duration: float = 0.1  # s

    @property
    def basin_fraction(self) -> float:
        return math.nan if self.basin is None else float(self.basin.mean())

    @property
    def moduli(self) -> np.ndarray:
        return np.sort(np.abs(self.fixed.eigenvalues))[::-1]

    def row(self) -> dict[str, float | str]:
        """The numbers of a table row (NaN where no limit cycle was found)."""
        nan3 = [math.nan] * 3
        z = self.fixed.point if self.fixed is not None else nan3
        moduli = self.moduli if self.fixed is not None else nan3
        return {"controller": self.label, "theta_st": z[0], "dtheta_st": z[1], "dtheta_sw": z[2],
                "residual": self.fixed.residual if self.fixed is not None else math.nan,
                "eig1": moduli[0], "eig2": moduli[1], "eig3": moduli[2],
                "eig_step_change": self.eigenvalue_step_change, "basin_fraction": self.basin_fraction,
                "kick_forward": self.kick[0], "kick_backward": self.kick[1],
                "push_forward": self.push[0], "push_backward": self.push[1]}


def checked_eigenvalues(stepper: analysis.Stepper, z: np.ndarray, eps: float = 1e-4) -> tuple[np.ndarray, float]:
    """Eigenvalues of ``∂P/∂z`` at ``z`` by central differences of step ``eps``, and the largest change of their
    sorted moduli when the step is ``eps / 10``."""
    if not 0.0 < eps < 1e-2:
        raise ValueError(f"eps must be in (0, 0.01), got {eps!r}")
    values = np.linalg.eigvals(analysis.jacobian(stepper, z, eps))
    fine = np.linalg.eigvals(analysis.jacobian(stepper, z, eps / 10))
    change = float(np.max(np.abs(np.sort(np.abs(values)) - np.sort(np.abs(fine)))))
    return values, change


def limit_cycle(stepper: analysis.Stepper, guess: np.ndarray = DEFAULT_GUESS, settle_steps: int = 30,
                tol: float = 1e-9, eps: float = 1e-4) -> tuple[analysis.FixedPoint | None, float]:
    """The period-one fixed point of ``stepper`` near where ``settle_steps`` strides from ``guess`` lead (Newton to
    ``tol``), with :func:`checked_eigenvalues`; (None, NaN) if the walker falls or Newton does not converge."""
    z = np.asarray(guess, dtype=float)
    for _ in range(settle_steps):
        z = stepper(z)
        if not np.all(np.isfinite(z)):
            return None, math.nan
    try:
        fixed = analysis.find_fixed_point(stepper, z, tol=tol, eps=eps)
    except RuntimeError:
        return None, math.nan
    values, change = checked_eigenvalues(stepper, fixed.point, eps)
    return analysis.FixedPoint(fixed.point, fixed.residual, values, fixed.iterations), change


def still_walking(env_id: str, policy, starts: np.ndarray, control_steps: int, forces=None, duration: float = 0.1,
                  target: np.ndarray | None = None, **env_kwargs) -> np.ndarray:
    """For each section point of ``starts`` (rows; with a hip push of ``forces[i]`` N for ``duration`` s if given),
    whether the walker under ``policy`` is still walking after ``control_steps`` control steps (no fall, a heel
    strike met), and, with ``target``, back within 1e-2 of it (``analysis.basin_of_attraction``)."""
    if forces is not None:
        # The ID's own task settings (a -v1's reward_version) go on the task that replaces its task.
        task_fields = {f.name for f in fields(SectionPushTask)}
        settings = {k: v for k, v in gym.spec(env_id).kwargs.items() if k in task_fields}
        env_kwargs["task"] = SectionPushTask(forces=np.asarray(forces, dtype=float), duration=duration, **settings)
    envs = gym.make_vec(env_id, num_envs=len(starts), max_episode_steps=control_steps + 1, **env_kwargs)
    try:
        z_star = np.zeros(3) if target is None else target
        return analysis.basin_of_attraction(envs, z_star, starts, policy, control_steps,
                                            tol=math.inf if target is None else 1e-2)
    finally:
        envs.close()


def smallest_falling(falls, max_value: float, points: int = 16, rounds: int = 2) -> tuple[float, float]:
    """The smallest positive and negative magnitudes (forward, backward) in (0, ``max_value``] for which
    ``falls(values)`` (batched, a bool per value) is True: a scan of ``points`` magnitudes per side, then
    ``rounds − 1`` scans between the last one survived and the first one that falls; inf where none falls. The
    set of falling magnitudes need not be an interval (a push can fell a walker that a larger one leaves walking, by
    moving its next heel strike): a falling range narrower than the first scan's spacing can be missed."""
    if points < 2 or rounds < 1:
        raise ValueError(f"points must be >= 2 and rounds >= 1, got {points!r} and {rounds!r}")
    low, high = np.zeros(2), np.full(2, float(max_value))
    for _ in range(rounds):
        with np.errstate(invalid="ignore"):
            grids = np.linspace(low, high, points + 1)[1:].T  # (side, point); the last point is the bound so far
        grids[~np.isfinite(grids)] = 0.0  # a side with no falling value left: its slots run the unperturbed gait
        fell = np.asarray(falls(np.concatenate([grids[0], -grids[1]]))).reshape(2, points)
        for side in range(2):
            if not np.isfinite(high[side]):
                continue
            if not fell[side].any():  # only in the first scan (later ones end at a value that fell)
                low[side] = high[side] = math.inf
                continue
            first = int(np.argmax(fell[side]))
            low[side], high[side] = (grids[side, first - 1] if first else low[side]), grids[side, first]
    return float(high[0]), float(high[1])


def analyse(label: str, policy, env_id: str = WALK_ID, guess: np.ndarray = DEFAULT_GUESS, grid: int = 30,
            control_steps: int = 1000, max_kick: float = 2.0, max_push: float = 150.0, points: int = 24,
            rounds: int = 2, push_duration: float = 0.1, **env_kwargs) -> StepMapResult:
    """The limit cycle, checked eigenvalues, basin (``grid`` × ``grid``) and falling kick and push of ``policy``
    on ``env_id`` (an analytic walker env; ``env_kwargs`` such as ``slope`` go to it)."""
    env = gym.make(env_id, max_episode_steps=100000, **env_kwargs)
    fixed, change = limit_cycle(analysis.env_stepper(env, policy), guess)
    env.close()
    if fixed is None:
        return StepMapResult(label, None)
    z = fixed.point
    theta, rate = np.linspace(*THETA_RANGE, grid), np.linspace(*RATE_RANGE, grid)
    starts = np.array([(t, r, z[2]) for t in theta for r in rate])
    basin = still_walking(env_id, policy, starts, control_steps, target=z, **env_kwargs).reshape(grid, grid)

    def kick_falls(kicks):
        return ~still_walking(env_id, policy, z + np.outer(kicks, [0.0, 1.0, 0.0]), control_steps, **env_kwargs)

    def push_falls(forces):
        return ~still_walking(env_id, policy, np.tile(z, (len(forces), 1)), control_steps, forces=forces,
                              duration=push_duration, **env_kwargs)

    return StepMapResult(label, fixed, change, basin, theta, rate,
                         kick=smallest_falling(kick_falls, max_kick, points, rounds),
                         push=smallest_falling(push_falls, max_push, points, rounds), push_duration=push_duration)

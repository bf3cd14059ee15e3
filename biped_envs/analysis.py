"""Limit-cycle analysis: step-to-step (Poincaré) maps, their fixed points, eigenvalues and energy per step.

The Poincaré section is "just after a heel strike". A *stepper* is any function that takes a point of that section
and returns the next one (NaN where the walker fell or stopped). Steppers are provided for the analytic compass
gait (with or without a policy), the simplest walker, the rimless wheel, and any Gymnasium env of this package with
any policy that has stable-baselines3's ``predict`` (so the same analysis runs on MuJoCo walkers and learned
controllers). On the section the compass gait is symmetric, ``θ_sw = −θ_st``, so its section coordinates are
``z = (θ_st, θ̇_st, θ̇_sw)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from biped_envs.evaluation import episode_actor
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    DTH_ST,
    DTH_SW,
    N_INPUT,
    TH_ST,
    TH_SW,
    heel_strike_rates,
    kinetic_energy,
    moving_foot_energy,
    potential_energy,
)
from biped_envs.models.integrator import integrate
from biped_envs.models.params import (
    GRAVITY,
    HIP_MASS,
    LEG_MASS,
    SIN_SLOPE,
    CompassGaitParams,
    RimlessWheelParams,
    SimplestWalkerParams,
)
from biped_envs.models.rimless_wheel import rimless_wheel_impact_ratio
from biped_envs.models.simplest_walker import simplest_walker_heel_strike
from biped_envs.models.systems import (
    HEEL_STRIKE,
    RIMLESS_WHEEL,
    SIMPLEST_WALKER,
    SINGLE_SUPPORT,
)

Stepper = Callable[[np.ndarray], np.ndarray]
TorquePolicy = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class FixedPoint:
    """A period-one gait: the section point, the residual |P(z) − z|, and the eigenvalues of ∂P/∂z there."""

    point: np.ndarray
    residual: float
    eigenvalues: np.ndarray
    iterations: int

    @property
    def stable(self) -> bool:
        return bool(np.all(np.abs(self.eigenvalues) < 1.0))

    @property
    def spectral_radius(self) -> float:
        return float(np.max(np.abs(self.eigenvalues)))


def section_to_state(z: np.ndarray) -> np.ndarray:
    """Compass-gait post-impact state (θ_st, θ_sw, θ̇_st, θ̇_sw) of the section point z = (θ_st, θ̇_st, θ̇_sw)."""
    return np.array([z[0], -z[0], z[1], z[2]])


def state_to_section(state: np.ndarray) -> np.ndarray:
    return np.array([state[0], state[2], state[3]])


def compass_gait_stepper(params: CompassGaitParams, policy: TorquePolicy | None = None, dt: float = 0.01,
                         max_time: float = 5.0) -> Stepper:
    """Step map of the analytic compass gait; ``policy`` maps the 4-vector gait state to the kernel's inputs
    (torques in N·m, held over each control step ``dt``), zero torque when omitted."""
    p = params.as_array()
    u = np.zeros(N_INPUT)
    n_steps = math.ceil(max_time / dt)

    def step(z: np.ndarray) -> np.ndarray:
        s = wk.new_walker_state()
        s[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = section_to_state(z)
        for _ in range(n_steps):
            if policy is not None:
                u[:] = policy(s[[TH_ST, TH_SW, DTH_ST, DTH_SW]])
            wk.walker_step(s, u, p, dt, dt)
            if s[wk.HEEL_STRUCK] and s[wk.MODE] == wk.SINGLE:
                return state_to_section(s[wk.POST_IMPACT:wk.POST_IMPACT + 4])
            if s[wk.MODE] != wk.SINGLE:
                break
        return np.full(3, np.nan)

    return step


def simplest_walker_stepper(params: SimplestWalkerParams, max_time: float = 20.0,
                            substep: float = 0.05) -> Stepper:
    """Step map of Garcia's simplest walker in dimensionless time (section point z = (θ_st, θ̇_st, θ̇_sw))."""
    p = params.as_array()
    u = np.zeros(N_INPUT)
    x = np.zeros(8)
    out = np.zeros(8)

    def step(z: np.ndarray) -> np.ndarray:
        x[:] = 0.0
        x[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = section_to_state(z)
        _, event = integrate(SIMPLEST_WALKER, x, u, p, max_time, substep, out)
        if event != HEEL_STRIKE:
            return np.full(3, np.nan)
        th1, _th2, dth1, dth2 = simplest_walker_heel_strike(out[TH_ST], out[TH_SW], out[DTH_ST])
        return np.array([th1, dth1, dth2])

    return step


def rimless_wheel_stepper(params: RimlessWheelParams, max_time: float = 20.0, substep: float = 0.01) -> Stepper:
    """Step map of the rimless wheel on its post-impact spoke rate (z = (θ̇⁺,)); NaN if it rocks back."""
    p = params.as_array()
    u = np.zeros(N_INPUT)
    x = np.zeros(8)
    out = np.zeros(8)
    ratio = rimless_wheel_impact_ratio(p)

    def step(z: np.ndarray) -> np.ndarray:
        x[:] = 0.0
        x[TH_ST] = -params.half_spoke_angle
        x[DTH_ST] = z[0]
        _, event = integrate(RIMLESS_WHEEL, x, u, p, max_time, substep, out)
        if event != 0:
            return np.full(1, np.nan)
        return np.array([ratio * out[DTH_ST]])

    return step


def env_stepper(env, policy=None, max_steps: int = 2000) -> Stepper:
    """Step map of a biped_envs environment under a policy with SB3's ``predict`` (zero action when None).

    Each call resets the env at the section point (through the ``init_state`` reset option) and runs to the next
    heel strike; the next section point is ``info["post_impact_state"]``.
    """
    def step(z: np.ndarray) -> np.ndarray:
        obs, _ = env.reset(options={"init_state": section_to_state(z)})
        zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
        act = episode_actor(policy) if policy is not None else lambda _: zero
        for _ in range(max_steps):
            obs, _, terminated, truncated, info = env.step(act(obs))
            if info["heel_strike"] and info["phase"] == "single":
                return state_to_section(np.asarray(info["post_impact_state"]))
            if terminated or truncated:
                break
        return np.full(3, np.nan)

    return step


def jacobian(stepper: Stepper, z: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """∂P/∂z by central differences."""
    z = np.asarray(z, dtype=float)
    jac = np.empty((z.size, z.size))
    for i in range(z.size):
        dz = np.zeros_like(z)
        dz[i] = eps
        jac[:, i] = (stepper(z + dz) - stepper(z - dz)) / (2 * eps)
    return jac


def find_fixed_point(stepper: Stepper, z0: np.ndarray, tol: float = 1e-12, max_iter: int = 30,
                     eps: float = 1e-6) -> FixedPoint:
    """Newton's method on P(z) − z from ``z0``. Raises RuntimeError if it does not converge to ``tol``."""
    z = np.asarray(z0, dtype=float).copy()
    for iteration in range(1, max_iter + 1):
        residual_vec = stepper(z) - z
        if not np.all(np.isfinite(residual_vec)):
            raise RuntimeError(f"the step map is undefined at {z} (the walker fell or stopped)")
        if np.max(np.abs(residual_vec)) < tol:
            break
        jac = jacobian(stepper, z, eps) - np.eye(z.size)
        z = z - np.linalg.solve(jac, residual_vec)
    else:
        raise RuntimeError(f"Newton did not converge in {max_iter} iterations (|P(z) − z| = "
                           f"{np.max(np.abs(residual_vec)):.3g})")
    residual = float(np.max(np.abs(stepper(z) - z)))
    eigenvalues = np.linalg.eigvals(jacobian(stepper, z, eps))
    return FixedPoint(point=z, residual=residual, eigenvalues=eigenvalues, iterations=iteration)


def walker_energy(s: np.ndarray, p: np.ndarray) -> float:
    """Total mechanical energy (J) of the walker array ``s`` in single support (fixed or moving stance foot) or at
    rest, the potential energy relative to the ground at the origin of the stance positions (the slope frame's
    x = 0), so that it is continuous across the moves of the stance position (slides, heel strikes)."""
    mode = s[wk.MODE]
    if mode == wk.MOVING:
        energy = moving_foot_energy(s, p)
    elif mode in (wk.SINGLE, wk.REST):
        energy = (kinetic_energy(s[TH_ST], s[TH_SW], s[DTH_ST], s[DTH_SW], p)
                  + potential_energy(s[TH_ST], s[TH_SW], p))
    else:
        raise ValueError(f"walker_energy needs single support or rest, got mode {mode!r}")
    mtot = p[HIP_MASS] + 2.0 * p[LEG_MASS]
    return energy - mtot * p[GRAVITY] * p[SIN_SLOPE] * s[wk.STANCE_X]


def energy_lost_per_step(z: np.ndarray, params: CompassGaitParams) -> float:
    """Kinetic energy (J) that the first passive heel strike from section point ``z`` dissipates.

    On a period-one passive gait it equals the potential energy the walker gains from the slope in one step.
    """
    p = params.as_array()
    x = np.zeros(wk.N_STATE)
    x[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = section_to_state(z)
    out = np.empty_like(x)
    _, event = integrate(SINGLE_SUPPORT, x, np.zeros(N_INPUT), p, 5.0, 0.01, out)
    if event != HEEL_STRIKE:
        raise RuntimeError("the walker did not reach a heel strike within 5 s")
    th1, th2, dth1, dth2 = out[TH_ST], out[TH_SW], out[DTH_ST], out[DTH_SW]
    w1, w2 = heel_strike_rates(th1, th2, dth1, dth2, p)
    return kinetic_energy(th1, th2, dth1, dth2, p) - kinetic_energy(th2, th1, w1, w2, p)


def basin_of_attraction(envs, z_star: np.ndarray, starts: np.ndarray, policy=None, control_steps: int = 1000,
                        tol: float = 1e-2) -> np.ndarray:
    """Which section points of ``starts`` (rows) a batched env (``gym.make_vec``, one env per start) carries to the
    fixed point ``z_star``: walked ``control_steps`` without an episode end, last post-impact point within ``tol``.

    Each env starts at its row through ``reset(options={"init_state": states})``; ``policy`` has SB3's ``predict``
    on the batch of observations (zero action when None), its ``state`` (a rule's memory, one row per env) passed
    back at each step and ``episode_start`` True at each env's first step.
    """
    starts = np.asarray(starts, dtype=float)
    n = len(starts)
    if envs.num_envs != n:
        raise ValueError(f"envs must have one env per start ({n}), got num_envs={envs.num_envs}")
    states = np.column_stack([starts[:, 0], -starts[:, 0], starts[:, 1], starts[:, 2]])
    obs, _ = envs.reset(seed=0, options={"init_state": states})
    alive = np.ones(n, dtype=bool)
    last = np.full((n, 3), np.nan)
    zero = np.zeros((n,) + envs.single_action_space.shape, dtype=np.float32)
    state, episode_start = None, np.ones(n, dtype=bool)
    for _ in range(control_steps):
        action = zero
        if policy is not None:
            action, state = policy.predict(obs, state=state, episode_start=episode_start, deterministic=True)
        obs, _, terminated, truncated, info = envs.step(action)
        episode_start = np.asarray(terminated) | np.asarray(truncated)
        struck = alive & np.asarray(info["heel_strike"], dtype=bool)
        last[struck] = state_to_section(np.asarray(info["post_impact_state"])[struck].T).T
        alive &= ~(np.asarray(terminated) | np.asarray(truncated))
    return alive & (np.max(np.abs(last - z_star), axis=1) < tol)


def smallest_falling_kick(stepper: Stepper, z_star: np.ndarray, steps: int, iterations: int = 16,
                          max_kick: float = 2.0) -> tuple[float, float]:
    """The smallest forward and backward change of θ̇_st at the section point ``z_star`` (rad/s) after which the
    walker falls within ``steps`` steps, by bisection in [0, ``max_kick``] (inf where even ``max_kick`` does not
    make it fall)."""
    def falls(kick: float) -> bool:
        z = z_star + np.array([0.0, kick, 0.0])
        for _ in range(steps):
            z = stepper(z)
            if not np.all(np.isfinite(z)):
                return True
        return False

    bounds = []
    for sign in (1.0, -1.0):
        if not falls(sign * max_kick):
            bounds.append(math.inf)
            continue
        low, high = 0.0, max_kick
        for _ in range(iterations):
            mid = 0.5 * (low + high)
            low, high = (low, mid) if falls(sign * mid) else (mid, high)
        bounds.append(high)
    return bounds[0], bounds[1]

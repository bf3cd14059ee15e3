"""One step (or a few) of the analytic compass gait, sampled finely, with its energies, torques and ZMP."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    DTH_ST,
    DTH_SW,
    N_INPUT,
    TH_ST,
    TH_SW,
    U_HIP,
    U_STANCE_ANKLE,
    WORK,
    kinetic_energy,
    potential_energy,
    single_support_reaction,
)
from biped_envs.models.params import CompassGaitParams

#: Inputs (``N_INPUT``, N·m and N) from the gait state (θ_st, θ_sw, θ̇_st, θ̇_sw).
InputLaw = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Trajectory:
    """Samples every ``dt`` from a post-impact state up to the ``steps``-th heel strike (its pre-impact sample
    last); ``states[:, i]`` are θ_st, θ_sw, θ̇_st, θ̇_sw, ``hip`` / ``ankle`` the torques, ``normal`` the stance
    foot's normal force, ``zmp`` its centre of pressure −τ_ankle / N (m from the ankle)."""

    times: np.ndarray
    states: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    hip: np.ndarray
    ankle: np.ndarray
    normal: np.ndarray
    work: float  # J: the actuators' positive work
    distance: float  # m: the stance ankle's advance
    fell: str  # "" or the fall reason

    @property
    def total(self) -> np.ndarray:
        return self.kinetic + self.potential

    @property
    def zmp(self) -> np.ndarray:
        return -self.ankle / self.normal


def record(params: CompassGaitParams, state, law: InputLaw | None = None, steps: int = 1, dt: float = 0.002,
           max_time: float = 10.0) -> Trajectory:
    """Integrate from the post-impact ``state`` under ``law`` (zero inputs when None), sampling every ``dt``."""
    p = params.as_array()
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = state
    u = np.zeros(N_INPUT)
    rows, torques, times = [], [], []
    t = 0.0
    for _ in range(int(max_time / dt)):
        if law is not None:
            u[:] = law(s[[TH_ST, TH_SW, DTH_ST, DTH_SW]])
        x = s[[TH_ST, TH_SW, DTH_ST, DTH_SW]].copy()
        rows.append(x)
        times.append(t)
        torques.append((u[U_HIP], u[U_STANCE_ANKLE], single_support_reaction(s, u, p)[1]))
        wk.walker_step(s, u, p, dt, dt)
        t += dt
        if s[wk.MODE] != wk.SINGLE or (s[wk.HEEL_STRUCK] and s[wk.STEPS] >= steps):
            break
    states = np.array(rows)
    torques = np.array(torques)
    kinetic = np.array([kinetic_energy(*row, p) for row in states])
    potential = np.array([potential_energy(row[0], row[1], p) for row in states])
    fell = wk.FALL_REASONS[int(s[wk.FALL_REASON])] if s[wk.MODE] == wk.FALLEN else ""
    return Trajectory(np.array(times), states, kinetic, potential, torques[:, 0], torques[:, 1], torques[:, 2],
                      float(s[WORK]), float(s[wk.STANCE_X]), fell)

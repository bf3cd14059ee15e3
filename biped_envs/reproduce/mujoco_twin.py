"""Cross-validate the MuJoCo compass twin against the analytic compass gait, walking passively down a slope.

Both start at the analytic model's passive limit cycle (its fixed point, found by Newton's method on the step map)
and walk with zero torque. The table compares the steps walked, the step period and the step length; the PNG shows
both models' stance and swing leg angles over time.

    python scripts/crossval_passive_compass.py [--steps 20] [--slope-deg 3] [--plot runs/crossval_passive_compass.png]

(``python -m biped_envs.reproduce`` puts the 3° case on the reproduction page.)

The MuJoCo step period is the mean time between heel strikes (each known to one 0.01 s control step, so the mean
over n steps to 0.01/n s); the step length is the mean advance of the stance foot per heel strike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from biped_envs import analysis
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import DTH_ST, DTH_SW, N_INPUT, N_STATE, TH_ST, TH_SW
from biped_envs.models.integrator import integrate
from biped_envs.models.params import CompassGaitParams
from biped_envs.models.systems import HEEL_STRIKE, SINGLE_SUPPORT
from biped_envs.mujoco import MujocoWalker
from biped_envs.tasks import THESIS_PASSIVE_STATE

CONTROL_DT = 0.01
#: The hip this low (fraction of the leg length) means the walker fell.
FALLEN_HIP_HEIGHT = 0.5


@dataclass(frozen=True)
class AnalyticGait:
    """The analytic passive limit cycle: its post-impact state, step period (s) and step length (m)."""

    params: CompassGaitParams
    state: np.ndarray
    period: float
    step_length: float


@dataclass(frozen=True)
class WalkRecord:
    """A passive walk: heel-strike times and stance-foot positions (the start, t = 0 and x = 0, first) and the
    leg angles at every control step."""

    heel_strike_times: np.ndarray
    stance_foot_x: np.ndarray
    times: np.ndarray
    theta_st: np.ndarray
    theta_sw: np.ndarray
    fell: bool

    @property
    def steps(self) -> int:
        return len(self.heel_strike_times) - 1

    @property
    def period(self) -> float:
        return float(np.mean(np.diff(self.heel_strike_times)))

    @property
    def step_length(self) -> float:
        return float(np.mean(np.diff(self.stance_foot_x)))


def analytic_passive_gait(slope: float) -> AnalyticGait:
    """The analytic compass gait's (point feet, biped_envs defaults) passive limit cycle on ``slope`` (rad)."""
    params = CompassGaitParams(slope=slope, foot_length=0.0)
    stepper = analysis.compass_gait_stepper(params)
    fixed_point = analysis.find_fixed_point(stepper, analysis.state_to_section(np.array(THESIS_PASSIVE_STATE)))
    state = analysis.section_to_state(fixed_point.point)
    x = np.zeros(N_STATE)
    x[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = state
    period, event = integrate(SINGLE_SUPPORT, x, np.zeros(N_INPUT), params.as_array(), 5.0, 0.01, np.empty_like(x))
    if event != HEEL_STRIKE:
        raise RuntimeError("the analytic limit cycle did not end in a heel strike")
    step_length = 2.0 * params.leg_length * math.sin(-state[0])
    return AnalyticGait(params, state, float(period), step_length)


def analytic_passive_walk(gait: AnalyticGait, steps: int) -> WalkRecord:
    """Walk the analytic model passively from its limit cycle for ``steps`` heel strikes."""
    s = wk.new_walker_state()
    s[[TH_ST, TH_SW, DTH_ST, DTH_SW]] = gait.state
    p, u = gait.params.as_array(), np.zeros(N_INPUT)
    times, theta_st, theta_sw, strikes, stance_x = [], [], [], [0.0], [0.0]
    t = 0.0
    while len(strikes) <= steps and s[wk.MODE] == wk.SINGLE:
        wk.walker_step(s, u, p, CONTROL_DT, CONTROL_DT)
        t += CONTROL_DT
        times.append(t)
        theta_st.append(s[TH_ST])
        theta_sw.append(s[TH_SW])
        if s[wk.HEEL_STRUCK]:
            strikes.append(t)
            stance_x.append(s[wk.STANCE_X])
    return WalkRecord(np.array(strikes), np.array(stance_x), np.array(times), np.array(theta_st),
                      np.array(theta_sw), fell=s[wk.MODE] != wk.SINGLE)


def mujoco_passive_walk(state: np.ndarray, slope: float, steps: int, max_time: float = 60.0) -> WalkRecord:
    """Walk the MuJoCo compass twin passively from ``state`` until ``steps`` heel strikes (or a fall)."""
    walker = MujocoWalker("compass", slope=slope, control_dt=CONTROL_DT)
    walker.set_gait_state(*state)
    fallen_height = FALLEN_HIP_HEIGHT * walker.params.leg_length
    times, theta_st, theta_sw, strikes, stance_x = [], [], [], [0.0], [0.0]
    fell = False
    for n in range(1, round(max_time / CONTROL_DT) + 1):
        walker.step()
        gait = walker.gait_state()
        times.append(n * CONTROL_DT)
        theta_st.append(gait[0])
        theta_sw.append(gait[1])
        if walker.heel_strike:
            strikes.append(n * CONTROL_DT)
            stance_x.append(walker.ankle_x()[0 if walker.stance_leg == "a" else 1])
            if len(strikes) > steps:
                break
        if walker.hip_position()[1] < fallen_height:
            fell = True
            break
    walker.close()
    return WalkRecord(np.array(strikes), np.array(stance_x), np.array(times), np.array(theta_st),
                      np.array(theta_sw), fell)


def comparison_table(gait: AnalyticGait, walk: WalkRecord) -> str:
    rows = [
        ("steps walked", f"{walk.steps}{' (fell)' if walk.fell else ''}", "limit cycle", ""),
        ("step period (s)", f"{walk.period:.4f}", f"{gait.period:.4f}",
         f"{100 * (walk.period / gait.period - 1):+.2f} %"),
        ("step length (m)", f"{walk.step_length:.4f}", f"{gait.step_length:.4f}",
         f"{100 * (walk.step_length / gait.step_length - 1):+.2f} %"),
    ]
    header = f"{'':18s}{'MuJoCo':>14s}{'analytic':>14s}{'difference':>14s}"
    return "\n".join([header] + [f"{a:18s}{b:>14s}{c:>14s}{d:>14s}" for a, b, c, d in rows])


def plot_leg_angles(analytic: WalkRecord, mujoco: WalkRecord, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    for ax, name, key in ((axes[0], "θ_st", "theta_st"), (axes[1], "θ_sw", "theta_sw")):
        ax.plot(analytic.times, getattr(analytic, key), label="analytic", linewidth=2.0)
        ax.plot(mujoco.times, getattr(mujoco, key), "--", label="MuJoCo", linewidth=1.2)
        ax.set_ylabel(f"{name} (rad)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[0].set_title("Passive compass gait on the slope: stance and swing leg angles")
    axes[1].set_xlabel("time (s)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def mujoco_twin_section(section, out: Path, fast: bool) -> None:
    """The MuJoCo compass twin walking passively from the analytic 3° limit cycle, on the reproduction page."""
    from biped_envs.reproduce.page import REPRODUCED

    steps = 5 if fast else 20
    gait = analytic_passive_gait(math.radians(3.0))
    walk = mujoco_passive_walk(gait.state, math.radians(3.0), steps)
    plot_leg_angles(analytic_passive_walk(gait, steps), walk, out / "mujoco_twin_passive.png")
    section.blocks.append("![passive twin](mujoco_twin_passive.png)\n\n*The MuJoCo compass twin against the "
                          "analytic compass gait, passive on 3° from its limit cycle*")
    section.text("```\n" + comparison_table(gait, walk) + "\n```")
    section.numbers.update(twin_steps=walk.steps, twin_period_error=walk.period / gait.period - 1)
    section.claim("3.5 (MuJoCo twin)", "the passive gait walks in a general-purpose simulator too", "—",
                  f"{walk.steps} steps{' (fell)' if walk.fell else ''}, period "
                  f"{100 * (walk.period / gait.period - 1):+.2f} %",
                  "", REPRODUCED if not walk.fell else "not reproduced", "soft contact; no impact law in MuJoCo")

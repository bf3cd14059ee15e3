"""Passive walking down a slope (thesis ch. 3.5, Fig. 3.6), and beyond it: bifurcation and basin of attraction."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from biped_envs import analysis
from biped_envs.models.params import CompassGaitParams
from biped_envs.reproduce.page import NOT_REPRODUCED, REPRODUCED, THESIS_ERROR, Section, fmt
from biped_envs.reproduce.trajectory import record
from biped_envs.tasks import THESIS_PASSIVE_STATE

THESIS_SLOPE = math.radians(3.0)


def passive_fixed_point(slope: float, guess=None) -> analysis.FixedPoint:
    """The passive compass gait's period-one gait on ``slope`` (rad), by Newton from ``guess`` (section point;
    the thesis' initial condition when None)."""
    start = analysis.state_to_section(np.array(THESIS_PASSIVE_STATE)) if guess is None else guess
    return analysis.find_fixed_point(analysis.compass_gait_stepper(CompassGaitParams(slope=slope)), start)


def fixed_points_by_slope(degrees) -> dict[float, analysis.FixedPoint]:
    """Fixed points on each slope of ``degrees`` by continuation from the thesis' 3° gait (up and down from 3°)."""
    points = {3.0: passive_fixed_point(THESIS_SLOPE)}
    for branch in (sorted(d for d in degrees if d < 3.0)[::-1], sorted(d for d in degrees if d > 3.0)):
        guess = points[3.0].point
        for deg in branch:
            points[deg] = passive_fixed_point(math.radians(deg), guess)
            guess = points[deg].point
    return {d: points[d] for d in sorted(points) if d in degrees or d == 3.0}


def iterate(stepper, z, n: int) -> np.ndarray:
    """``n`` iterates of the step map from ``z`` (rows; NaN rows after a fall)."""
    out = [np.asarray(z, dtype=float)]
    for _ in range(n):
        out.append(stepper(out[-1]) if np.all(np.isfinite(out[-1])) else np.full_like(out[-1], np.nan))
    return np.array(out)


def fig_3_6(section: Section, out: Path, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = CompassGaitParams(slope=THESIS_SLOPE)
    fixed = passive_fixed_point(THESIS_SLOPE)
    z_star = fixed.point
    traj = record(params, analysis.section_to_state(z_star), dt=0.004 if fast else 0.001)
    stepper = analysis.compass_gait_stepper(params)
    n_iter = 8 if fast else 20
    iterates = iterate(stepper, analysis.state_to_section(np.array(THESIS_PASSIVE_STATE)), n_iter)
    errors = np.max(np.abs(iterates - z_star), axis=1)
    th1, th2 = traj.states[:, 0], traj.states[:, 1]
    crossing = int(np.argmin(np.abs(th1 - th2)[5:-5])) + 5  # the swing leg passes the stance leg
    pe_peak = int(np.argmax(traj.potential))
    ke_min = int(np.argmin(traj.kinetic))
    drift = float(np.max(np.abs(traj.total - traj.total[0])))
    t = traj.times
    section.numbers.update(fixed_theta=z_star[0], fixed_rate_st=z_star[1], fixed_rate_sw=z_star[2],
                           energy_drift=drift, pe_peak_time=t[pe_peak], crossing_time=t[crossing],
                           convergence_error=errors[-1], step_period=t[-1])

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    ax = axes[0]
    ax.plot(t, traj.kinetic, label="kinetic")
    ax.plot(t, traj.potential, label="potential (rel. stance ankle)")
    ax.plot(t, traj.total, label="total")
    ax.axvline(t[crossing], color="k", ls=":", label="legs cross")
    ax.axvline(t[pe_peak], color="C1", ls="--", label="potential peak")
    ax.set_xlabel("time (s)"), ax.set_ylabel("J"), ax.set_title("(a) energies over one step (Fig. 3.6a)")
    ax.legend(fontsize=7)
    ax = axes[1]
    for i, name in enumerate(("θ_st", "θ_sw", "θ̇_st", "θ̇_sw")):
        ax.plot(t, traj.states[:, i], ls="-" if i < 2 else "--", label=name)
    ax.axvline(t[crossing], color="k", ls=":")
    ax.set_xlabel("time (s)"), ax.set_ylabel("rad, rad/s"), ax.set_title("(b) angles and rates (Fig. 3.6b)")
    ax.legend(fontsize=7)
    ax = axes[2]
    ax.semilogy(np.arange(len(errors)), errors, "o-")
    ax.set_xlabel("step"), ax.set_ylabel("max |z_k − z*|")
    ax.set_title("convergence from the thesis' initial condition")
    ax.grid(alpha=0.3)
    fig.suptitle("Passive compass gait on 3° at its limit cycle (mH = 10, m = 5, a = b = 0.5, L = 1)")
    fig.tight_layout()
    section.figure(fig, out, "fig_3_6_passive_step.png",
                   "Fig. 3.6: one passive step at the limit cycle (energies; angles and rates) and the approach to "
                   "it from the thesis' initial condition")

    section.text(f"Limit cycle on 3° (Newton on the step map, residual {fixed.residual:.1e}): post-impact "
                 f"(θ_st, θ̇_st, θ̇_sw) = ({fmt(z_star[0], 6)}, {fmt(z_star[1], 6)}, {fmt(z_star[2], 6)}), "
                 f"eigenvalue moduli {', '.join(fmt(m, 4) for m in np.sort(np.abs(fixed.eigenvalues))[::-1])}; "
                 f"step period {t[-1]:.3f} s. Total energy over the step is constant to {drift:.1e} J. The potential "
                 f"energy peaks at t = {t[pe_peak]:.3f} s (θ_st = {th1[pe_peak]:+.4f}: the stance leg near "
                 f"the normal, the hip highest) and the legs cross at t = {t[crossing]:.3f} s (θ_st = "
                 f"{th1[crossing]:+.4f}); kinetic energy is least at t = {t[ke_min]:.3f} s.")
    section.claim("3.5, Fig. 3.6a", "total energy constant over a step, lost at the impact", "constant",
                  f"drift {drift:.1e} J; impact loss {analysis.energy_lost_per_step(z_star, params):.4f} J", "",
                  REPRODUCED, "RK8 integration; the loss equals the slope's m g d sin γ")
    lag = t[crossing] - t[pe_peak]
    section.claim("3.5, Fig. 3.6a", "potential energy peaks when the swing leg passes the stance leg",
                  "at the crossing", f"peak {t[pe_peak]:.3f} s, crossing {t[crossing]:.3f} s", f"{lag:+.3f} s",
                  THESIS_ERROR if abs(lag) > 0.02 else REPRODUCED,
                  f"the legs cross at θ_st = {th1[crossing]:+.3f}, before mid-stance; the potential peaks later, "
                  f"at θ_st = {th1[pe_peak]:+.3f}, with the hip near its highest, where the kinetic energy is least "
                  f"({t[ke_min]:.3f} s; the thesis says the two extremes differ)")
    section.claim("3.5", "from (−0.2720, 0.2720, 1.09, 0.3) the walker reaches a stable gait", "stable gait",
                  f"limit cycle ({fmt(z_star[0])}, {fmt(-z_star[0])}, {fmt(z_star[1])}, {fmt(z_star[2])}); "
                  f"|z − z*| {errors[0]:.3f} → {errors[-1]:.1e} in {n_iter} steps", f"{errors[0]:.3f} at the start",
                  REPRODUCED if errors[-1] < 1e-3 else NOT_REPRODUCED,
                  f"spectral radius {fixed.spectral_radius:.3f} < 1; the printed state is a starting guess near it")


def bifurcation(section: Section, out: Path, fast: bool) -> None:
    """Post-impact stance angle over the last steps of a long passive walk against the slope."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    degrees = np.linspace(0.5, 5.6, 8 if fast else 120)
    transient, kept = (15, 6) if fast else (150, 60)
    guess = analysis.state_to_section(np.array(THESIS_PASSIVE_STATE))
    xs, ys, first_doubling = [], [], None
    for deg in degrees:
        stepper = analysis.compass_gait_stepper(CompassGaitParams(slope=math.radians(deg)))
        z = guess.copy()
        try:  # start on the period-one branch (stable or not), perturbed: the attractor is what it goes to
            z = analysis.find_fixed_point(stepper, guess).point
            guess = z.copy()
            z = z + np.array([1e-4, 0.0, 0.0])
        except RuntimeError:
            pass
        orbit = iterate(stepper, z, transient + kept)[-kept:, 0]
        orbit = orbit[np.isfinite(orbit)]
        if first_doubling is None and orbit.size and np.ptp(orbit) > 1e-4:
            first_doubling = float(deg)
        xs += [deg] * orbit.size
        ys += list(orbit)
    section.numbers["first_period_doubling_deg"] = np.nan if first_doubling is None else first_doubling
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot(xs, ys, ",k" if not fast else ".k", markersize=2)
    ax.set_xlabel("slope (deg)"), ax.set_ylabel("post-impact θ_st (rad)")
    ax.set_title(f"passive compass gait: post-impact stance angle over steps {transient}–{transient + kept}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    section.figure(fig, out, "bifurcation_passive.png",
                   "Bifurcation diagram of the passive walker against slope (period doubling towards chaos)")
    where = "none on this grid" if first_doubling is None else f"{first_doubling:.2f}°"
    section.text(f"The period-one gait loses stability (first spread of the post-impact angle over the kept steps): "
                 f"{where} ({len(degrees)} slopes from {degrees[0]}° to {degrees[-1]}°); the thesis mentions "
                 "bifurcation "
                 "but avoids it (ch. 3.5).")

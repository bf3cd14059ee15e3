"""Level-ground walking (thesis ch. 3.6–3.7, 4.2): the virtual slope and the springs and dampers, with their ZMP."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import rule_baselines
from biped_envs import analysis
from biped_envs.reproduce.passive import fixed_points_by_slope
from biped_envs.reproduce.page import NOT_REPRODUCED, REPRODUCED, Section, digits_verdict, fmt
from biped_envs.models.compass_gait import (
    heel_strike_rates,
    kinetic_energy,
    potential_energy,
    single_support_accel,
    single_support_reaction,
)
from biped_envs.reproduce.trajectory import Trajectory, record
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE

PRINTED_ZMP_4DEG = (-0.087, 0.089)  # m, ch. 4.2.1
PRINTED_SPRING_ZMP = (-0.165, 0.03)  # m, ch. 4.2.2, Ka = 7500, Kh = 5000


def torque_law(policy):
    """The rule's torques as analytic-model inputs from the gait state (single support, no torque limits)."""
    obs = np.zeros(8)

    def inputs(state: np.ndarray) -> np.ndarray:
        obs[:4] = state
        return np.r_[policy.torques(obs), 0.0, 0.0]

    return inputs


def level_env():
    return gym.make("biped_envs/CompassGaitWalk-v0")


def eq_4_7(traj: Trajectory, params) -> np.ndarray:
    """Thesis eq. 4.7 as printed, Z = (τ1 + τ2 − g sin θ (mH L + m a)) / ((mH + m) g), on our trajectory
    (τ1 the stance ankle's torque, τ2 the hip's, θ the stance angle)."""
    g, mh, m, L, a = params.gravity, params.hip_mass, params.leg_mass, params.leg_length, params.leg_com
    return (traj.ankle + traj.hip - g * np.sin(traj.states[:, 0]) * (mh * L + m * a)) / ((mh + m) * g)


def virtual_gravity_gait(env, slope: float, formulation: str, dt: float, guess=None):
    policy = rule_baselines.make("virtual_gravity", env, slope=slope, formulation=formulation)
    law = torque_law(policy)
    stepper = analysis.compass_gait_stepper(env.unwrapped.params, law, dt=dt)
    start = np.array([-0.3, 1.14, 0.22]) if guess is None else guess
    return analysis.find_fixed_point(stepper, start, tol=1e-10), law


def virtual_slope(section: Section, out: Path, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env = level_env()
    params = env.unwrapped.params
    dt = 0.001 if fast else 0.0005
    phi = math.radians(4.0)
    printed = np.array(THESIS_VIRTUAL_SLOPE_STATE)[[0, 2, 3]]
    gaits = {f: virtual_gravity_gait(env, phi, f, dt) for f in ("slope", "asano")}
    section.text("Limit cycles of the `virtual_gravity` rule at φ = 4° on level ground (Newton on the step map of "
                 f"the analytic walker, torques held over {dt * 1000:g} ms), against the thesis' printed initial "
                 "condition (−0.2989, 0.2989, 1.1413, 0.2167):")
    rows = []
    for f, (fixed, _) in gaits.items():
        z = fixed.point
        rows.append([f"`{f}`", fmt(z[0]), fmt(z[1]), fmt(z[2]),
                     "yes" if np.allclose(np.round(z, 4), printed, atol=1e-9) else "no"])
    section.table(["formulation", "θ_st", "θ̇_st", "θ̇_sw", "all four printed digits"], rows)
    section.text("`slope` turns gravity by φ (the walker is exactly the passive walker of slope φ); `asano` adds "
                 "Asano and Yamakita's virtual field g tan φ along the ground to the real gravity, so the total is "
                 "g / cos φ at φ: the same gait with rates × 1/√cos φ = 1.00122 — the thesis' digits. "
                 "(`rule_baselines.make(\"virtual_gravity\", env, formulation=\"asano\")`.)")
    z_a = gaits["asano"][0].point
    z_s = gaits["slope"][0].point
    for i, (name, decimals) in enumerate((("θ_st", 4), ("θ̇_st", 4), ("θ̇_sw", 4))):
        diff, verdict = digits_verdict(printed[i], z_a[i], decimals)
        section.claim("4.2.1", f"4° virtual-slope gait {name} (Asano's field)", f"{printed[i]:.4f}",
                      fmt(z_a[i]), diff, verdict,
                      f"turned-gravity reading gives {fmt(z_s[i])}")
    section.numbers.update(asano_theta=z_a[0], asano_rate_st=z_a[1], asano_rate_sw=z_a[2], slope_rate_st=z_s[1])

    fixed, law = gaits["asano"]
    traj = record(params, analysis.section_to_state(fixed.point), law, dt=dt)
    cop, printed_z = traj.zmp, eq_4_7(traj, params)
    section.numbers.update(cop_min_4=float(cop.min()), cop_max_4=float(cop.max()),
                           eq47_min_4=float(printed_z.min()), eq47_max_4=float(printed_z.max()))
    t = traj.times
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for i, name in enumerate(("θ_st", "θ_sw", "θ̇_st", "θ̇_sw")):
        axes[0].plot(t, traj.states[:, i], ls="-" if i < 2 else "--", label=name)
    axes[0].set_title("gait over one step, φ = 4° (Asano)", fontsize=9), axes[0].legend(fontsize=7)
    axes[1].plot(t, traj.hip, label="hip τ")
    axes[1].plot(t, traj.ankle, label="stance ankle τ")
    axes[1].set_title("torques (N·m)", fontsize=9), axes[1].legend(fontsize=7)
    axes[2].plot(t, 100 * cop, label="centre of pressure −τ_ankle / N (ours)")
    axes[2].plot(t, 100 * printed_z, "--", label="eq. 4.7 as printed, on our trajectory")
    axes[2].axhspan(100 * PRINTED_ZMP_4DEG[0], 100 * PRINTED_ZMP_4DEG[1], color="0.9", label="thesis range")
    axes[2].set_title("ZMP over one step (Fig. 4.5a), cm from the ankle", fontsize=9), axes[2].legend(fontsize=7)
    for ax in axes:
        ax.set_xlabel("time (s)"), ax.grid(alpha=0.3)
    fig.tight_layout()
    section.figure(fig, out, "fig_4_5a_virtual_slope_step.png",
                   "Fig. 4.5a: the 4° virtual-slope gait, its torques and its ZMP over one step")
    for k, (bound, value, z47) in enumerate(zip(PRINTED_ZMP_4DEG, (cop.min(), cop.max()),
                                                (printed_z.min(), printed_z.max()))):
        section.claim("4.2.1, Fig. 4.5a", f"ZMP {'min' if k == 0 else 'max'} over a step at 4°",
                      f"{100 * bound:.1f} cm", f"{100 * value:.1f} cm (eq. 4.7 on ours: {100 * z47:.1f} cm)",
                      f"{100 * (value - bound):+.1f} cm", NOT_REPRODUCED,
                      "the centre of pressure of a massless foot is −τ_ankle / N exactly; eq. 4.7 adds the legs' "
                      "gravity moment, and neither gives the printed range (item 3, below)")

    degrees = np.array([1.0, 2.0, 3.0, 4.0, 5.0]) if not fast else np.array([1.0, 4.0, 5.0])
    rows, ranges, cots = [], [], []
    passive = fixed_points_by_slope(tuple(degrees))
    for deg in degrees:  # from the passive gait of the slope, rates scaled to Asano's field
        guess = passive[deg].point * np.array([1.0, *(2 * [1 / math.sqrt(math.cos(math.radians(deg)))])])
        fx, lw = virtual_gravity_gait(env, math.radians(deg), "asano", dt, guess)
        tr = record(params, analysis.section_to_state(fx.point), lw, dt=dt)
        c47 = eq_4_7(tr, params)
        cot = tr.work / (params.total_mass * params.gravity * tr.distance)
        ranges.append((deg, tr.zmp.min(), tr.zmp.max(), c47.min(), c47.max()))
        cots.append((deg, cot))
        rows.append([f"{deg:g}°", f"{100 * tr.zmp.min():.1f} … {100 * tr.zmp.max():.1f}",
                     f"{100 * c47.min():.1f} … {100 * c47.max():.1f}", f"{cot:.4f}",
                     f"{math.tan(math.radians(deg)):.4f}",
                     f"{fx.spectral_radius:.3f}"])
    ranges.sort(), cots.sort(), rows.sort()
    r = np.array(ranges)
    c = np.array(cots)
    section.numbers["cot_4"] = float(c[c[:, 0] == 4.0, 1][0])
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    axes[0].fill_between(r[:, 0], 100 * r[:, 1], 100 * r[:, 2], alpha=0.4, label="centre of pressure (ours)")
    axes[0].plot(r[:, 0], 100 * r[:, 3], "C1--", r[:, 0], 100 * r[:, 4], "C1--")
    axes[0].plot([], [], "C1--", label="eq. 4.7 as printed, on our trajectory")
    low, high = 100 * np.array(PRINTED_ZMP_4DEG)
    axes[0].errorbar([4.0], [(low + high) / 2], yerr=(high - low) / 2, fmt="k.", capsize=4, label="thesis at 4°")
    axes[0].set_xlabel("virtual slope φ (deg)"), axes[0].set_ylabel("ZMP range over a step (cm)")
    axes[0].set_title("Fig. 4.5b: ZMP range against virtual slope", fontsize=9), axes[0].legend(fontsize=7)
    axes[1].plot(c[:, 0], c[:, 1], "o-", label="positive work / (W d)")
    axes[1].plot(c[:, 0], np.tan(np.radians(c[:, 0])), "k:", label="tan φ")
    axes[1].set_xlabel("virtual slope φ (deg)"), axes[1].set_ylabel("cost of transport")
    axes[1].set_title("cost of transport (ch. 3.6)", fontsize=9), axes[1].legend(fontsize=7)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    section.figure(fig, out, "fig_4_5b_virtual_slope_range.png",
                   "Fig. 4.5b: ZMP range and cost of transport against the virtual slope (Asano's field)")
    section.table(["φ", "centre of pressure (cm)", "eq. 4.7 on ours (cm)", "COT", "tan φ", "spectral radius"], rows)
    section.text("The COT is the actuators' positive work per weight and distance. Asano's field does work "
                 "m g tan φ per metre of travel, so COT = tan φ where the ankle and hip powers do not cancel.")
    grows = bool(np.all(np.diff(r[:, 2] - r[:, 1]) > 0))
    section.claim("4.2.1, Fig. 4.5b", "the ZMP range grows with the virtual slope (1°–5°)", "grows",
                  "grows" if grows else "does not grow monotonically", "", REPRODUCED if grows else NOT_REPRODUCED,
                  "centre-of-pressure range, table below")


def pinned_foot_walk(params, law, state, max_time: float, dt: float = 0.002) -> tuple[Trajectory, int]:
    """The thesis' own reading of ch. 3.7: the compass gait with its stance foot pinned (no foot, no contact limits,
    the ZMP judged afterwards), RK4 at ``dt`` with the heel strike at the step where θ_st + θ_sw crosses zero past
    mid-stance. Returns the trajectory and the heel strikes in ``max_time``."""
    p = params.as_array()
    x = np.zeros(8)
    x[[0, 1, 3, 4]] = state
    u = np.zeros(5)

    def rhs(xx: np.ndarray) -> np.ndarray:
        u[:] = law(xx[[0, 1, 3, 4]])
        d = np.zeros(8)
        d[0], d[1] = xx[3], xx[4]
        d[3], d[4] = single_support_accel(xx, u, p)
        return d

    rows, torques, steps = [], [], 0
    for _ in range(int(max_time / dt)):
        u[:] = law(x[[0, 1, 3, 4]])
        rows.append(x[[0, 1, 3, 4]].copy())
        torques.append((u[0], u[1], single_support_reaction(x, u, p)[1]))
        k1 = rhs(x)
        k2 = rhs(x + dt / 2 * k1)
        k3 = rhs(x + dt / 2 * k2)
        k4 = rhs(x + dt * k3)
        new = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if abs(new[0]) > 1.5:  # the hip is on the ground
            break
        if new[0] > 0 and x[0] + x[1] < 0 <= new[0] + new[1]:
            w1, w2 = heel_strike_rates(new[0], new[1], new[3], new[4], p)
            x = np.zeros(8)
            x[0], x[1], x[3], x[4] = new[1], new[0], w1, w2
            steps += 1
        else:
            x = new
    states, torques = np.array(rows), np.array(torques)
    kinetic = np.array([kinetic_energy(*row, p) for row in states])
    potential = np.array([potential_energy(row[0], row[1], p) for row in states])
    traj = Trajectory(dt * np.arange(len(states)), states, kinetic, potential, torques[:, 0], torques[:, 1],
                      torques[:, 2], 0.0, 0.0, "")
    return traj, steps


def spring_damper(section: Section, out: Path, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    env = level_env()
    params = env.unwrapped.params
    start = np.array(THESIS_VIRTUAL_SLOPE_STATE)
    policy = rule_baselines.make("spring_damper", env)
    with_foot = record(params, start, torque_law(policy), steps=3, dt=0.001)
    traj, pinned_steps = pinned_foot_walk(params, torque_law(policy), start, 2.0 if fast else 6.0)
    t = traj.times
    power_ankle = traj.ankle * traj.states[:, 2]
    power_hip = traj.hip * (traj.states[:, 3] - traj.states[:, 2])
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for i, name in enumerate(("θ_st", "θ_sw", "θ̇_st", "θ̇_sw")):
        axes[0].plot(t, traj.states[:, i], ls="-" if i < 2 else "--", label=name)
    axes[0].set_title("states (Fig. 3.9a)", fontsize=9), axes[0].legend(fontsize=7)
    axes[1].plot(t, traj.kinetic, label="kinetic"), axes[1].plot(t, traj.potential, label="potential")
    axes[1].plot(t, traj.total, label="total"), axes[1].set_title("energy, J (Fig. 3.9b)", fontsize=9)
    axes[1].legend(fontsize=7)
    axes[2].plot(t, traj.ankle, label="ankle τ"), axes[2].plot(t, traj.hip, label="hip τ")
    axes[2].plot(t, power_ankle, "--", label="ankle power (W)"), axes[2].plot(t, power_hip, "--", label="hip power")
    axes[2].set_title("torques and power (Fig. 3.10)", fontsize=9), axes[2].legend(fontsize=7)
    for ax in axes:
        ax.set_xlabel("time (s)"), ax.grid(alpha=0.3)
    fig.suptitle(f"springs and dampers, Ka = 7500, Kh = 5000, critical damping, stance foot pinned, from the 4° "
                 f"gait's state: {pinned_steps} heel strikes in {t[-1]:.1f} s (on our 0.30 m foot: "
                 f"{with_foot.fell} in the first control step)", fontsize=10)
    fig.tight_layout()
    section.figure(fig, out, "fig_3_9_spring_damper.png",
                   "Figs. 3.9–3.10: states, energy, torques and power of the spring-damper walker, stance foot "
                   "pinned as in the thesis' simulation")
    readings, horizon = [], 2.0 if fast else 8.0
    for scale in (1.0, 0.1, 0.01, 0.001):
        for rest in (0.0, 0.3, 0.6):
            pol = rule_baselines.make("spring_damper", env, ankle_stiffness=7500 * scale,
                                      hip_stiffness=5000 * scale, hip_rest_angle=rest)
            tr, n_steps = pinned_foot_walk(params, torque_law(pol), start, horizon, dt=0.004)
            cop = tr.zmp[np.isfinite(tr.zmp)]
            fell = len(tr.times) < int(horizon / 0.004)
            readings.append([f"{7500 * scale:g} / {5000 * scale:g}", f"{rest:g}", str(n_steps),
                             f"hip on the ground at {tr.times[-1]:.2f} s" if fell else f"up at {horizon:g} s",
                             f"{100 * cop.min():.1f} … {100 * cop.max():.1f}"])
    section.text("The thesis simulated the compass gait with a pinned stance foot and judged the ZMP afterwards. "
                 "Read that way (no foot limits), with the stiffnesses as printed and scaled down, critical "
                 "damping, from the 4° gait's state:")
    section.table(["Ka / Kh (N·m/rad)", "hip rest angle P (rad)", "heel strikes", "end", "−τ_a / N (cm)"], readings)
    section.numbers["spring_damper_pinned_steps"] = float(max(int(r[2]) for r in readings))

    stiffness = np.linspace(1000.0, 10000.0, 4 if fast else 10)
    survived = np.zeros((len(stiffness), len(stiffness)))
    zmp_span = np.full_like(survived, np.nan)
    for i, ka in enumerate(stiffness):
        for j, kh in enumerate(stiffness):
            pol = rule_baselines.make("spring_damper", env, ankle_stiffness=ka, hip_stiffness=kh)
            tr = record(params, start, torque_law(pol), steps=5, dt=0.002, max_time=4.0)
            survived[i, j] = tr.times[-1]
            zmp_span[i, j] = 100 * (tr.zmp.max() - tr.zmp.min())
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    for ax, data, title in ((axes[0], survived, "time before a fall (s), 5 steps max"),
                            (axes[1], zmp_span, "ZMP span until then (cm)")):
        im = ax.pcolormesh(stiffness, stiffness, data.T, shading="nearest")
        fig.colorbar(im, ax=ax)
        ax.set_xlabel("Ka (N·m/rad)"), ax.set_ylabel("Kh (N·m/rad)"), ax.set_title(title, fontsize=9)
    fig.tight_layout()
    section.figure(fig, out, "fig_4_6b_spring_damper_surface.png",
                   "Fig. 4.6b: over (Ka, Kh) with critical damping, how long the walker stays up and its ZMP span")
    section.numbers["spring_damper_time"] = float(t[-1])
    section.claim("3.7, 4.2.2, Fig. 4.6a", "Ka = 7500, Kh = 5000, critical damping: a stable gait, ZMP −16.5 … 3 cm",
                  "stable, −16.5 … 3 cm", f"on our foot: {with_foot.fell} at once (longest over the (Ka, Kh) "
                  f"grid {survived.max():.2f} s); pinned foot: {pinned_steps} heel strikes", "", NOT_REPRODUCED,
                  f"the stiff, critically damped ankle spring's torque at the first instant ({with_foot.ankle[0]:.0f} "
                  "N·m at the 4° gait's state) tips the stance foot at once; pinned, the springs hold the walker "
                  "or it falls, without a step, in every reading of the table (item 2)")

"""The rimless wheel (thesis ch. 3.1–3.2): impact loss, steady rolling and the minimum rate to keep rolling."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from biped_envs import analysis
from biped_envs.models.params import RimlessWheelParams
from biped_envs.models.rimless_wheel import minimum_post_impact_rate, steady_rolling_rate
from biped_envs.reproduce.page import REPRODUCED, THESIS_ERROR, Section

SPOKES = (6, 8, 10, 12)


def simulated_minimum_rate(params: RimlessWheelParams, iterations: int) -> float:
    """The smallest post-impact rate from which the integrated wheel completes its step, by bisection."""
    stepper = analysis.rimless_wheel_stepper(params)
    low, high = 0.0, 3.0
    for _ in range(iterations):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if np.isfinite(stepper(np.array([mid])))[0] else (mid, high)
    return high


def printed_eq_3_9(params: RimlessWheelParams) -> float:
    """Thesis eq. 3.9 as printed: θ̇ > (1 / cos α) √(g sin φ / (L cos α)), α = 2π/n."""
    alpha = 2 * math.pi / params.spokes
    return math.sqrt(params.gravity * math.sin(params.slope) / (params.leg_length * math.cos(alpha))) / math.cos(alpha)


def rimless_wheel(section: Section, out: Path, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    slopes = np.linspace(0.01, 0.3, 5 if fast else 30)
    bisections = 14 if fast else 40
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    worst_min, worst_steady, ratio_err = 0.0, 0.0, 0.0
    for k, n in enumerate(SPOKES):
        closed, simulated, printed, steady_c, steady_s = [], [], [], [], []
        for slope in slopes:
            params = RimlessWheelParams(spokes=n, slope=float(slope))
            closed.append(minimum_post_impact_rate(params))
            simulated.append(simulated_minimum_rate(params, bisections))
            printed.append(printed_eq_3_9(params))
            post, pre = steady_rolling_rate(params)
            steady_c.append(post)
            try:
                steady_s.append(analysis.find_fixed_point(analysis.rimless_wheel_stepper(params),
                                                          np.array([max(post, 0.5)])).point[0])
            except RuntimeError:
                steady_s.append(np.nan)
            step = analysis.rimless_wheel_stepper(params)(np.array([post]))[0]
            if np.isfinite(step):
                ratio_err = max(ratio_err, abs(step - post))
        closed, simulated = np.array(closed), np.array(simulated)
        worst_min = max(worst_min, float(np.max(np.abs(closed - simulated))))
        ok = np.isfinite(steady_s)
        worst_steady = max(worst_steady, float(np.max(np.abs(np.array(steady_c)[ok] - np.array(steady_s)[ok]))))
        c = f"C{k}"
        axes[0].plot(slopes, closed, color=c, label=f"n = {n} closed form")
        axes[0].plot(slopes, simulated, "o", color=c, markersize=3)
        axes[0].plot(slopes, printed, ":", color=c)
        axes[1].plot(slopes, steady_c, color=c, label=f"n = {n}")
        axes[1].plot(slopes, steady_s, "o", color=c, markersize=3)
    axes[0].set_title("minimum post-impact rate to vault the apex\n(lines: closed form, dots: simulation, "
                      "dotted: eq. 3.9 as printed)", fontsize=9)
    axes[1].set_title("steady rolling post-impact rate\n(lines: corrected eq. 3.2 balance, dots: simulated "
                      "fixed point)", fontsize=9)
    for ax in axes[:2]:
        ax.set_xlabel("slope γ (rad)"), ax.set_ylabel("θ̇⁺ (rad/s)"), ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    ns = np.arange(4, 25)
    axes[2].plot(ns, 1 - np.cos(2 * np.pi / ns) ** 2, "o-")
    axes[2].set_xlabel("spokes n"), axes[2].set_ylabel("fraction of kinetic energy lost")
    axes[2].set_title("impact loss 1 − cos²(2π/n) (eq. 3.4–3.6)", fontsize=9)
    axes[2].grid(alpha=0.3)
    fig.tight_layout()
    section.figure(fig, out, "rimless_wheel.png",
                   "Rimless wheel: minimum rate, steady rolling rate and impact loss against slope and spokes")
    section.numbers.update(rimless_min_rate_error=worst_min, rimless_steady_error=worst_steady,
                           rimless_fixed_point_step_error=ratio_err)
    params = RimlessWheelParams(spokes=8, slope=0.08)
    gain_true = 2 * params.leg_length * math.sin(math.pi / 8) * math.sin(params.slope)
    gain_printed = 2 * params.leg_length * math.sin(2 * math.pi / 8) * math.sin(math.pi / 8)
    section.claim("3.2, eq. 3.3–3.6", "impact keeps θ̇⁺ = cos(2π/n) θ̇⁻ (massless spokes)", "cos(2π/n)",
                  f"step map at the closed-form fixed point maps it to itself within {ratio_err:.1e} rad/s", "",
                  REPRODUCED, "angular momentum about the landing spoke's foot")
    section.claim("3.2, eq. 3.2", "hub drop per step ΔZ = 2 L sin α sin(π/n)", "2 L sin α sin(π/n)",
                  f"2 L sin γ sin(π/n): n = 8, γ = 0.08: {gain_true:.4f} m (printed form: {gain_printed:.4f} m)",
                  f"×{gain_printed / gain_true:.1f}", THESIS_ERROR,
                  "α (the inter-spoke angle) stands where the slope's sin γ belongs; the corrected balance matches "
                  f"the simulated steady rolling to {worst_steady:.1e} rad/s")
    p12 = RimlessWheelParams(spokes=12, slope=0.04)
    section.claim("3.2, eq. 3.9", "minimum rate for steady rolling", "(1/cos α) √(g sin φ / (L cos α))",
                  f"√(2 (g/L)(1 − cos(π/n − γ))): n = 12, γ = 0.04: {minimum_post_impact_rate(p12):.4f} rad/s "
                  f"(printed form {printed_eq_3_9(p12):.4f})", f"max |closed form − simulation| {worst_min:.1e}",
                  THESIS_ERROR, "eq. 3.9 does not follow from the energy balance; the vault condition matches the "
                  "bisected simulation")

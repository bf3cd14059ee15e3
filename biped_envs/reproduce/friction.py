"""Friction and the start from rest (thesis ch. 5): static reactions, the rear-ankle torque, slip bounds."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from biped_envs.models.compass_gait import N_INPUT, N_STATE, TH_ST, TH_SW, U_TRAILING_ANKLE, rest_reactions
from biped_envs.models.params import CompassGaitParams
from biped_envs.reproduce.page import CLOSE, REPRODUCED, THESIS_ERROR, Section

RUBBER, STEEL = 0.8, 0.23  # thesis ch. 5.1.3


def reactions(params: CompassGaitParams, half_angle: float, rear_torque: float = 0.0):
    """(front R_x, front R_y, rear R_x, rear R_y) standing at ±``half_angle`` with a rear-ankle ``rear_torque``."""
    x = np.zeros(N_STATE)
    x[TH_ST], x[TH_SW] = -half_angle, half_angle
    u = np.zeros(N_INPUT)
    u[U_TRAILING_ANKLE] = rear_torque
    return rest_reactions(x, u, params.as_array())


def toe_torque(params: CompassGaitParams, half_angle: float) -> float:
    """The push (N·m, positive) that puts the rear centre of pressure at the toe, from the statics (linear)."""
    def margin(torque: float) -> float:
        return torque - params.toe_length * reactions(params, half_angle, -torque)[3]

    m0, m1 = margin(0.0), margin(1.0)
    return -m0 / (m1 - m0)


def printed_eq_5_1(params: CompassGaitParams, half_angle: float) -> float:
    m, mh, g, a, L = params.leg_mass, params.hip_mass, params.gravity, params.leg_com, params.leg_length
    r = params.toe_length
    return m * g * (r - a * math.sin(half_angle)) + mh * g / 2 * (r - L * math.sin(half_angle))


def slip_torque(params: CompassGaitParams, half_angle: float, mu: float) -> float:
    """The largest push (N·m) before either flat foot leaves its friction cone (statics, linear in the torque)."""
    torques = np.linspace(0.0, 200.0, 4001)
    for torque in torques:
        ffx, ffy, rfx, rfy = reactions(params, half_angle, -torque)
        if abs(ffx) > mu * ffy or abs(rfx) > mu * rfy:
            return float(torque)
    return math.inf


def friction(section: Section, out: Path, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    params = CompassGaitParams()
    m, mh, g, a, L = params.leg_mass, params.hip_mass, params.gravity, params.leg_com, params.leg_length
    rows = []
    for alpha in (0.1, 0.2, 0.3):
        ffx, ffy, rfx, rfy = reactions(params, alpha)
        printed = (m * g * a + mh * g * L * math.tan(alpha) / 2) / L
        rows.append([alpha, f"{rfy:.3f}", f"{m * g + mh * g / 2:.3f}", f"{rfx:.3f}",
                     f"{math.tan(alpha) * (m * g * a / L + mh * g / 2):.3f}", f"{printed:.3f}"])
    section.text("Standing on two flat feet at ±α, no torque (ch. 5.1.4):")
    section.table(["α (rad)", "R_y rear (ours)", "m g + M g / 2", "R_x rear (ours)", "tan α (m g a / L + M g / 2)",
                   "printed (m g a + M g L tan α / 2) / L"], rows)
    ffx, ffy, rfx, rfy = reactions(params, 0.2)
    section.claim("5.1.4", "static R_y = m g + M g / 2 on each foot", f"{m * g + mh * g / 2:.2f} N", f"{rfy:.2f} N",
                  f"{rfy - (m * g + mh * g / 2):+.1e}", REPRODUCED, "symmetric statics")
    printed = (m * g * a + mh * g * L * math.tan(0.2) / 2) / L
    section.claim("5.1.4", "static R_x = (m g a + M g L tan α / 2) / L (α = 0.2)", f"{printed:.2f} N",
                  f"{abs(rfx):.2f} N", f"{abs(rfx) - printed:+.2f} N", THESIS_ERROR,
                  "the leg term lacks tan α: a leg mass above its foot (α = 0) needs no friction")

    alphas = np.linspace(0.16, 0.45, 12 if fast else 59)
    ours = np.array([toe_torque(params, al) for al in alphas])
    thesis = np.array([printed_eq_5_1(params, al) for al in alphas])
    rubber = np.array([slip_torque(params, al, RUBBER) for al in alphas])
    steel = np.array([slip_torque(params, al, STEEL) for al in alphas])
    w = params.total_mass * g
    closed = params.toe_length * w / 2 / (1 - params.toe_length / (2 * L * np.sin(alphas)))
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    axes[0].plot(alphas, ours, label="ours: rear centre of pressure at the toe (statics)")
    axes[0].plot(alphas, closed, "k:", label="closed form r (W/2) / (1 − r / (2 L sin α))")
    axes[0].plot(alphas, thesis, "--", label="thesis eq. 5.1 as printed")
    axes[0].plot(alphas, w * L * np.sin(alphas), label="front foot unloads: W L sin α")
    axes[0].set_xlabel("half-angle α (rad)"), axes[0].set_ylabel("rear-ankle push (N·m)")
    axes[0].set_title("rear-ankle torque to put the reaction at the toe (ch. 5.1.4)", fontsize=9)
    axes[0].legend(fontsize=7), axes[0].grid(alpha=0.3)
    axes[1].plot(alphas, rubber, label=f"rubber μ = {RUBBER}")
    axes[1].plot(alphas, steel, label=f"steel μ = {STEEL}")
    axes[1].plot(alphas, ours, "k--", label="rear heel rises")
    axes[1].set_xlabel("half-angle α (rad)"), axes[1].set_ylabel("push at which a flat foot slips (N·m)")
    axes[1].set_title("no-slip bound R_x ≤ μ R_y (eq. 5.2) on two flat feet", fontsize=9)
    axes[1].legend(fontsize=7), axes[1].grid(alpha=0.3)
    fig.tight_layout()
    section.figure(fig, out, "friction_start.png",
                   "Ch. 5: the rear-ankle push that lifts the heel, eq. 5.1 as printed, and the no-slip bounds")
    at = float(toe_torque(params, 0.2))
    steel_standing = math.atan(STEEL * (m * g + mh * g / 2) / (m * g * a / L + mh * g / 2))
    eq51 = printed_eq_5_1(params, 0.2)
    section.numbers.update(toe_torque_02=at, eq_5_1_02=eq51, slip_rubber_02=slip_torque(params, 0.2, RUBBER),
                           slip_steel_02=slip_torque(params, 0.2, STEEL))
    section.claim("5.1.4, eq. 5.1", "rear-ankle torque that puts the reaction at the toe (α = 0.2, r = 0.15)",
                  f"{eq51:.3f} N·m", f"{at:.2f} N·m", f"{at - eq51:+.2f} N·m", THESIS_ERROR,
                  "eq. 5.1 subtracts the legs' and hip's gravity moment about the ankle, which the leg pin carries, "
                  "not the massless foot (whose unloaded centre of pressure is at the ankle), and keeps the rear load "
                  "at W/2, while the push moves load onto it: R_ry = W/2 + τ / (2 L sin α), so "
                  "τ = r (W/2) / (1 − r / (2 L sin α))")
    section.text(f"At α = 0.2 a flat foot would slip at a push of {section.numbers['slip_rubber_02']:.1f} N·m on "
                 f"rubber and {section.numbers['slip_steel_02']:.1f} N·m on steel (the front foot, as the push "
                 f"unloads it); the heel rises first, at {at:.2f} N·m, and from there the four-bar's own friction "
                 f"checks apply (Fig. 6.9). On steel a stance wider than {steel_standing:.3f} rad slips with no "
                 "torque at all (the zero bound in the figure): there R_x = tan α (m g a / L + M g / 2) reaches "
                 f"{STEEL} R_y.")
    for name, mu, printed in (("rubber", RUBBER, 38.0), ("steel", STEEL, 16.0)):
        ours_deg = math.degrees(math.atan(mu))
        section.claim("5.1.3", f"friction angle atan μ, {name} (μ = {mu})", f"{printed:.0f}°", f"{ours_deg:.2f}°",
                      f"{ours_deg - printed:+.2f}°", CLOSE if name == "rubber" else THESIS_ERROR,
                      "38.66° printed truncated to 38°" if name == "rubber" else
                      f"atan 0.23 = 12.95°; 16° would need μ = tan 16° = {math.tan(math.radians(16)):.3f}")

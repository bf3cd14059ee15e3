"""The evaluation report's figures (matplotlib, no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (after choosing the headless backend)
import numpy as np  # noqa: E402


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def learning_curves(curves: dict[str, list[dict]], rule_success: dict[str, float], path: Path) -> None:
    """Evaluation success against training timesteps, one line per PPO seed; rules as horizontal lines."""
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for colour, (label, runs) in zip(plt.cm.tab10.colors, curves.items()):
        for index, curve in enumerate(runs):
            ax.plot(curve["timesteps"], curve["success"], color=colour, alpha=0.8,
                    label=label if index == 0 else None)
    for style, (label, success) in zip(("--", ":", "-."), rule_success.items()):
        ax.axhline(success, color="k", linestyle=style, label=label)
    ax.set_xlabel("training timesteps")
    ax.set_ylabel("evaluation success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8)
    _save(fig, path)


def success_vs_push(rows: list[dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(6, 4))
    for label in dict.fromkeys(r["policy"] for r in rows):
        mine = [r for r in rows if r["policy"] == label]
        ax.errorbar([r["push_force"] for r in mine], [r["success"] for r in mine],
                    yerr=[r["success_std_over_runs"] for r in mine], marker="o", capsize=3, label=label)
    ax.set_xlabel("push force on the hip (N, held 0.1 s)")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=8)
    _save(fig, path)


def _break_at_impacts(angle, rate):
    """NaN between samples where the legs swapped roles, so the plot does not draw the jump as a line."""
    angle, rate = np.asarray(angle, dtype=float), np.asarray(rate, dtype=float)
    jumps = np.nonzero(np.abs(np.diff(angle)) > 0.1)[0] + 1
    return np.insert(angle, jumps, np.nan), np.insert(rate, jumps, np.nan)


def phase_portraits(traces: dict[str, dict], path: Path) -> None:
    """Leg angle against rate over one episode, stance and swing phases: a closed orbit is a limit cycle."""
    fig, axes = plt.subplots(1, max(1, len(traces)), figsize=(3.6 * max(1, len(traces)), 3.4), squeeze=False)
    for ax, (label, trace) in zip(axes[0], traces.items()):
        ax.plot(*_break_at_impacts(trace["theta_st"], trace["dtheta_st"]), lw=0.8, label="stance")
        ax.plot(*_break_at_impacts(trace["theta_sw"], trace["dtheta_sw"]), lw=0.8, label="swing")
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("θ (rad)")
        ax.set_ylabel("θ̇ (rad/s)")
        ax.legend(fontsize=7)
    _save(fig, path)


def zmp_traces(traces: dict[str, dict], path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for label, trace in traces.items():
        ax.plot(trace["time"], np.asarray(trace["zmp"]) * 100, lw=0.8, label=label)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("ZMP from the stance ankle (cm)")
    ax.legend(fontsize=8)
    _save(fig, path)

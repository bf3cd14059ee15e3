"""The four-bar push-off (thesis ch. 6.5, Figs. 6.5–6.9, MuJoCo in ADAMS' place): analytic model against MuJoCo.

From rest on two flat feet, legs ``half_angle`` either side of the normal, the same constant rear-ankle torque
(``torque_factor`` × the onset torque, which puts the rear centre of pressure at the toe) drives the analytic
four-bar (``biped_envs.models.walker``, mode ``PUSH_OFF``) and the footed MuJoCo walker. The comparison runs
over the analytic push-off phase, which with a constant torque ends when the unloading front foot leaves its
friction cone. It compares, like thesis Figs. 6.5–6.9, the link angles (front leg, rear leg, rear foot pitch), their
angular accelerations, both ground reactions, and the slip condition |R_x| − μ R_y of both contacts.

    python scripts/crossval_four_bar.py [--half-angle 0.2] [--torque-factor 1.2] [--plot docs/crossval_four_bar.png]

(``python -m biped_envs.reproduce`` puts the default case on the reproduction page.)

Models. The analytic walker is ``CompassGaitParams()`` (massless feet 0.30 m long, the ankle mid-foot). The MuJoCo
walker is ``MujocoWalker("footed", ankle_from_heel=0.15, foot_mass=0.005)``: the same ankle position (the MuJoCo
default, 0.10 m from the heel, puts the rear toe 0.20 m ahead of the ankle, and at half-angle 0.2 the stance is
then as narrow as the toe is long: the push-off would lift the front foot at its onset), and feet of 5 g.

Contact. The MuJoCo walker keeps the envs' own contact (``biped_envs.mujoco.models``: impedance 0.9 at the
surface, which keeps the front foot, carrying only 5–10 N in this push-off, on the ground while its leg turns).
The MuJoCo samples are one physics step (2 ms) apart, read after ``mj_forward`` at the sampled state, so that
accelerations and contact forces belong to the same state as the angles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    BETA,
    N_INPUT,
    N_STATE,
    TH_ST,
    TH_SW,
    U_TRAILING_ANKLE,
    push_off_reactions,
    push_off_solve,
    rest_reactions,
)
from biped_envs.models.params import CompassGaitParams
from biped_envs.mujoco import MujocoWalker

SAMPLE_DT = 0.002  # s: one MuJoCo physics step
FOOT_MASS = 0.005  # kg: nearly massless MuJoCo feet
ANKLE_FROM_HEEL = 0.15  # m: the analytic default, mid-foot
#: Channels of a record, in the order of its ``values`` columns.
CHANNELS = ("theta_front", "theta_rear", "beta", "ddtheta_front", "ddtheta_rear", "ddbeta",
            "front_rx", "front_ry", "rear_rx", "rear_ry")
ANGLES, ACCELERATIONS, FRONT_REACTION, REAR_REACTION = slice(0, 3), slice(3, 6), slice(6, 8), slice(8, 10)


@dataclass(frozen=True)
class PushOffRecord:
    """Samples every ``SAMPLE_DT`` from the first step of the push-off: ``values[:, i]`` is ``CHANNELS[i]``."""

    times: np.ndarray
    values: np.ndarray
    end: str  # what ended the four-bar: a fall reason, "toe_off", "heel_down", or "time" (still in it)

    def channel(self, name: str) -> np.ndarray:
        return self.values[:, CHANNELS.index(name)]


def onset_torque(params: CompassGaitParams, half_angle: float) -> float:
    """Rear-ankle torque that puts the rear centre of pressure at the toe when standing (negative: a push-off)."""
    x = np.zeros(N_STATE)
    x[TH_ST], x[TH_SW] = -half_angle, half_angle
    u = np.zeros(N_INPUT)

    def toe_margin(torque: float) -> float:
        u[U_TRAILING_ANKLE] = torque
        return -torque - params.toe_length * rest_reactions(x, u, params.as_array())[3]

    m0, m1 = toe_margin(0.0), toe_margin(1.0)  # the statics are linear in the torque
    return -m0 / (m1 - m0)


def analytic_push_off(params: CompassGaitParams, half_angle: float, torque: float,
                      max_time: float = 2.0) -> PushOffRecord:
    """The analytic walker from rest under a constant rear-ankle ``torque``, while it is in the four-bar."""
    s = wk.new_walker_state()
    s[TH_ST], s[TH_SW] = -half_angle, half_angle
    s[wk.MODE] = wk.REST
    u = np.zeros(N_INPUT)
    u[U_TRAILING_ANKLE] = torque
    p = params.as_array()
    times, rows = [], []
    for k in range(1, round(max_time / SAMPLE_DT) + 1):
        wk.walker_step(s, u, p, SAMPLE_DT, SAMPLE_DT)
        if s[wk.MODE] != wk.PUSH_OFF:
            break
        x = s[:N_STATE]
        times.append(k * SAMPLE_DT)
        rows.append([x[TH_ST], x[TH_SW], x[BETA], *push_off_solve(x, u, p)[:3], *push_off_reactions(x, u, p)])
    if s[wk.MODE] == wk.FALLEN:
        end = wk.FALL_REASONS[int(s[wk.FALL_REASON])]
    else:
        end = {wk.SINGLE: "toe_off", wk.REST: "heel_down", wk.PUSH_OFF: "time"}[int(s[wk.MODE])]
    return PushOffRecord(np.array(times), np.array(rows), end)


def four_bar_walker() -> MujocoWalker:
    """The footed MuJoCo walker of the comparison (module docstring), with the envs' contact."""
    return MujocoWalker("footed", control_dt=SAMPLE_DT, timestep=SAMPLE_DT, ankle_from_heel=ANKLE_FROM_HEEL,
                        foot_mass=FOOT_MASS)


def _ground_reactions(walker: MujocoWalker) -> tuple[float, float, float, float]:
    """(front R_x, front R_y, rear R_x, rear R_y): the ground's force on each foot at the current state, slope
    frame (legs a and b are the front and rear legs of the push-off)."""
    m, d = walker.model, walker.data
    feet = {m.geom(f"{part}_{side}").id: i for i, side in enumerate("ab") for part in ("heel", "toe")}
    sums = np.zeros((2, 2))
    force = np.zeros(6)
    for i in range(d.ncon):
        contact = d.contact[i]
        if contact.geom2 in feet:
            foot, sign = feet[contact.geom2], 1.0
        elif contact.geom1 in feet:
            foot, sign = feet[contact.geom1], -1.0
        else:
            continue
        mujoco.mj_contactForce(m, d, i, force)  # on geom2, in the contact frame (rows: normal, tangents)
        world = contact.frame.reshape(3, 3).T @ force[:3]
        sums[foot] += sign * world[[0, 2]]
    return sums[0, 0], sums[0, 1], sums[1, 0], sums[1, 1]


def mujoco_push_off(half_angle: float, torque: float, duration: float) -> PushOffRecord:
    """The footed MuJoCo walker from rest under a constant rear-ankle ``torque`` for ``duration`` s, while both
    feet are on the ground."""
    walker = four_bar_walker()
    m, d = walker.model, walker.data
    walker.set_rest_pose(half_angle)
    walker.apply_torques(trailing_ankle=torque)
    rooty, hip, ankle_b = (int(m.joint(name).dofadr[0]) for name in ("rooty", "hip", "ankle_b"))
    times, rows = [], []
    end = "time"
    for k in range(1, round(duration / SAMPLE_DT) + 1):
        walker.step()
        if walker.phase != "double":
            end = "lift_off"
            break
        mujoco.mj_forward(m, d)  # accelerations and contact forces at the sampled state
        q = d.qpos
        theta_front, theta_rear = q[rooty], q[rooty] + q[hip]
        beta = theta_rear + q[ankle_b]  # the rear foot's pitch, heel raised > 0
        a = d.qacc
        accelerations = (a[rooty], a[rooty] + a[hip], a[rooty] + a[hip] + a[ankle_b])
        times.append(k * SAMPLE_DT)
        rows.append([theta_front, theta_rear, beta, *accelerations, *_ground_reactions(walker)])
    walker.close()
    return PushOffRecord(np.array(times), np.array(rows), end)


#: The comparison of accelerations and reactions leaves out MuJoCo's onset transient (its heel contact unloads
#: over a few steps and the 5 g rear foot's β̈ rings for about 20 ms) and the last moments of the phase (the front
#: foot, about to slip in both models, unloads and leaves the ground 8 ms before the analytic slip).
ONSET_TRANSIENT = 0.03  # s
END_MARGIN = 0.01  # s


@dataclass(frozen=True)
class Comparison:
    """Largest differences over the samples both records have: the angles over all of them, the rest over the
    phase less its first ``ONSET_TRANSIENT`` and last ``END_MARGIN`` seconds (and, ``*_whole``, over all)."""

    samples: int
    analytic_samples: int
    angle_deg: float  # max over the three angles
    acceleration: float  # rad/s², max over the three
    front_reaction: float  # N, max over R_x and R_y
    rear_reaction: float
    slip_condition: float  # N, max over both contacts of |R_x| − μ R_y
    front_reaction_whole: float
    rear_reaction_whole: float

    @property
    def phase_fraction(self) -> float:
        """The fraction of the analytic push-off that MuJoCo spends in the four-bar too."""
        return self.samples / self.analytic_samples


def slip_condition(record: PushOffRecord, friction: float) -> np.ndarray:
    """|R_x| − μ R_y of the front and rear contacts (columns): negative while the contact sticks (Fig. 6.9)."""
    return np.stack([np.abs(record.channel(f"{c}_rx")) - friction * record.channel(f"{c}_ry")
                     for c in ("front", "rear")], axis=1)


def compare(analytic: PushOffRecord, mujoco_record: PushOffRecord, friction: float) -> Comparison:
    n = min(len(analytic.times), len(mujoco_record.times))
    diff = np.abs(analytic.values[:n] - mujoco_record.values[:n])
    slip = np.abs(slip_condition(analytic, friction)[:n] - slip_condition(mujoco_record, friction)[:n])
    inner = slice(round(ONSET_TRANSIENT / SAMPLE_DT), n - round(END_MARGIN / SAMPLE_DT))
    return Comparison(n, len(analytic.times), float(np.degrees(diff[:, ANGLES].max())),
                      float(diff[inner, ACCELERATIONS].max()), float(diff[inner, FRONT_REACTION].max()),
                      float(diff[inner, REAR_REACTION].max()), float(slip[inner].max()),
                      float(diff[:, FRONT_REACTION].max()), float(diff[:, REAR_REACTION].max()))


def comparison_table(analytic: PushOffRecord, mujoco_record: PushOffRecord, c: Comparison) -> str:
    n = c.samples
    span = {name: float(np.ptp(analytic.values[:n, i])) for i, name in enumerate(CHANNELS)}
    front, rear = analytic.channel("front_ry")[:n], analytic.channel("rear_ry")[:n]
    rows = [
        ("push-off phase (s)", f"{mujoco_record.times[n - 1]:.3f} ({mujoco_record.end})",
         f"{analytic.times[-1]:.3f} ({analytic.end})", f"MuJoCo in the four-bar {100 * c.phase_fraction:.1f} %"),
        ("max |Δ angle| (deg)", f"{c.angle_deg:.3f}", "", f"whole phase; β spans {math.degrees(span['beta']):.1f}°"),
        ("max |Δ ang. accel.| (rad/s²)", f"{c.acceleration:.3f}", "", f"β̈ spans {span['ddbeta']:.2f}"),
        ("max |Δ front reaction| (N)", f"{c.front_reaction:.2f}", "",
         f"whole phase {c.front_reaction_whole:.2f}; R_y {front.min():.1f} to {front.max():.1f}"),
        ("max |Δ rear reaction| (N)", f"{c.rear_reaction:.2f}", "",
         f"whole phase {c.rear_reaction_whole:.2f}; R_y {rear.min():.1f} to {rear.max():.1f}"),
        ("max |Δ slip condition| (N)", f"{c.slip_condition:.2f}", "", "|R_x| − μ R_y, both contacts"),
    ]
    header = f"{'':30s}{'MuJoCo':>18s}{'analytic':>16s}   note (accelerations, reactions: phase less its " \
             f"first {1000 * ONSET_TRANSIENT:.0f} ms and last {1000 * END_MARGIN:.0f} ms)"
    return "\n".join([header] + [f"{a:30s}{b:>18s}{c_:>16s}   {d}" for a, b, c_, d in rows])


def plot_comparison(analytic: PushOffRecord, mujoco_record: PushOffRecord, friction: float, path: Path,
                    title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(5, 1, figsize=(9, 14), sharex=True)
    panels = [
        (axes[0], ("theta_front", "theta_rear", "beta"), ("θ front", "θ rear", "β rear foot"), "angle (rad)",
         "link angles (Fig. 6.5)"),
        (axes[1], ("ddtheta_front", "ddtheta_rear", "ddbeta"), ("θ̈ front", "θ̈ rear", "β̈"), "rad/s²",
         "angular accelerations (Fig. 6.6)"),
        (axes[2], ("rear_rx", "rear_ry"), ("R_x", "R_y"), "N", "rear (toe) ground reaction (Fig. 6.7)"),
        (axes[3], ("front_rx", "front_ry"), ("R_x", "R_y"), "N", "front foot ground reaction (Fig. 6.8)"),
    ]
    for ax, names, labels, unit, panel_title in panels:
        for i, (name, label) in enumerate(zip(names, labels)):
            colour = f"C{i}"
            ax.plot(analytic.times, analytic.channel(name), color=colour, linewidth=2.2, alpha=0.6,
                    label=f"{label} analytic")
            ax.plot(mujoco_record.times, mujoco_record.channel(name), "--", color=colour, linewidth=1.2,
                    label=f"{label} MuJoCo")
        ax.set_ylabel(unit)
        ax.set_title(panel_title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=3, loc="best")
    slip_a, slip_m = slip_condition(analytic, friction), slip_condition(mujoco_record, friction)
    for i, contact in enumerate(("front", "rear")):
        axes[4].plot(analytic.times, slip_a[:, i], color=f"C{i}", linewidth=2.2, alpha=0.6,
                     label=f"{contact} analytic")
        axes[4].plot(mujoco_record.times, slip_m[:, i], "--", color=f"C{i}", linewidth=1.2,
                     label=f"{contact} MuJoCo")
    axes[4].axhline(0.0, color="k", linewidth=0.8)
    axes[4].set_ylabel("|R_x| − μ R_y (N)")
    axes[4].set_title("slip condition, slipping above 0 (Fig. 6.9)", fontsize=10)
    axes[4].grid(alpha=0.3)
    axes[4].legend(fontsize=7, ncol=2)
    axes[4].set_xlabel("time since the rear ankle torque was applied (s)")
    fig.suptitle(title, fontsize=11)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def run(half_angle: float, torque_factor: float):
    """Both push-offs of one case: (params, torque, analytic record, MuJoCo record, comparison)."""
    params = CompassGaitParams()
    torque = torque_factor * onset_torque(params, half_angle)
    analytic = analytic_push_off(params, half_angle, torque)
    mujoco_record = mujoco_push_off(half_angle, torque, analytic.times[-1])
    return params, torque, analytic, mujoco_record, compare(analytic, mujoco_record, params.friction)


def four_bar_section(section, out: Path, fast: bool) -> None:
    """The default case (half-angle 0.2, 1.2 × the onset torque) on the reproduction page."""
    from biped_envs.reproduce.page import REPRODUCED

    half_angle, factor = 0.2, 1.2
    params, torque, analytic, mujoco_record, c = run(half_angle, factor)
    plot_comparison(analytic, mujoco_record, params.friction, out / "fig_6_5_four_bar.png",
                    f"Four-bar push-off from rest (half-angle {half_angle} rad, rear ankle {torque:.1f} N·m): "
                    "analytic vs MuJoCo footed walker")
    section.blocks.append("![Figs. 6.5–6.9](fig_6_5_four_bar.png)\n\n*Figs. 6.5–6.9: link angles, angular "
                          "accelerations, both ground reactions and the slip condition, analytic four-bar against "
                          "the MuJoCo footed walker (MuJoCo in ADAMS' place)*")
    section.text("```\n" + comparison_table(analytic, mujoco_record, c) + "\n```")
    section.numbers.update(four_bar_angle_deg=c.angle_deg, four_bar_phase_fraction=c.phase_fraction,
                           four_bar_reaction=max(c.front_reaction, c.rear_reaction))
    weight = params.total_mass * params.gravity
    section.claim("6.5, Figs. 6.5–6.9", "the derived four-bar and the dynamic simulation agree (angles, "
                  "accelerations, reactions, slip condition)", "almost equal",
                  f"angles within {c.angle_deg:.2f}°, accelerations {c.acceleration:.2f} rad/s², reactions "
                  f"{max(c.front_reaction, c.rear_reaction):.2f} N "
                  f"({100 * max(c.front_reaction, c.rear_reaction) / weight:.1f} % "
                  "of the weight)", "", REPRODUCED,
                  f"MuJoCo's soft contact in ADAMS' place; the phase ends in a front-foot slip ({analytic.end}) after "
                  f"{analytic.times[-1]:.3f} s")

"""Step-map analysis beyond the thesis (basins, closed-loop limit cycles) and the investigation of the claims that
were not reproduced before (issue 17, items 1–6)."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import rule_baselines
from biped_envs import analysis
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import N_INPUT, TH_ST, TH_SW, U_TRAILING_ANKLE, rest_reactions
from biped_envs.models.params import CompassGaitParams
from biped_envs.reproduce.page import Section, fmt
from biped_envs.tasks import THESIS_VIRTUAL_SLOPE_STATE

PPO_RUN = Path(__file__).resolve().parents[2] / "trained_agents" / "ppo" / "CompassGaitWalk-v0_seed0"


def basin(env_id: str, z_star: np.ndarray, policy, theta: np.ndarray, rate: np.ndarray, control_steps: int,
          **env_kwargs) -> np.ndarray:
    """``analysis.basin_of_attraction`` over the grid θ_st × θ̇_st (θ_sw = −θ_st, θ̇_sw = z*'s), rows θ."""
    starts = np.array([(t, r, z_star[2]) for t in theta for r in rate])
    envs = gym.make_vec(env_id, num_envs=len(starts), **env_kwargs)
    inside = analysis.basin_of_attraction(envs, z_star, starts, policy, control_steps)
    envs.close()
    return inside.reshape(len(theta), len(rate))


def closed_loop_fixed_point(env, policy, guess: np.ndarray):
    stepper = analysis.env_stepper(env, policy)
    z = np.asarray(guess, dtype=float)
    for _ in range(30):  # walk towards the attractor first: Newton then starts close to it
        nxt = stepper(z)
        if not np.all(np.isfinite(nxt)):
            return None, stepper
        z = nxt
    try:
        return analysis.find_fixed_point(stepper, z, tol=1e-9), stepper
    except RuntimeError:
        return None, stepper


def step_maps(section: Section, out: Path, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from agents.policies import load_ppo
    from biped_envs.reproduce.passive import THESIS_SLOPE, passive_fixed_point

    n = 10 if fast else 60
    control_steps = 250 if fast else 1000
    z_p = passive_fixed_point(THESIS_SLOPE).point
    theta = np.linspace(-0.45, -0.02, n)
    rate = np.linspace(0.4, 2.0, n)
    passive_basin = basin("biped_envs/CompassGaitPassive-v0", z_p, None, theta, rate, control_steps,
                          max_episode_steps=control_steps + 1)
    walk = gym.make("biped_envs/CompassGaitWalk-v0", max_episode_steps=100000)
    controllers = {"rule:virtual_gravity": rule_baselines.make("virtual_gravity", walk, slope=math.radians(4.0)),
                   "ppo:CompassGaitWalk-v0_seed0": load_ppo(PPO_RUN)}
    rows, basins = [], {"passive (3° slope)": (passive_basin, z_p)}
    fp = passive_fixed_point(THESIS_SLOPE)
    kick_p = analysis.smallest_falling_kick(analysis.compass_gait_stepper(CompassGaitParams(slope=THESIS_SLOPE)),
                                            z_p, 10 if fast else 30, 8 if fast else 16)
    rows.append(["passive, 3° slope", ", ".join(fmt(v) for v in z_p),
                 ", ".join(fmt(m, 3) for m in np.sort(np.abs(fp.eigenvalues))[::-1]), f"{passive_basin.mean():.3f}",
                 f"+{kick_p[0]:.3f} / −{kick_p[1]:.3f}"])
    guess = np.array(THESIS_VIRTUAL_SLOPE_STATE)[[0, 2, 3]]
    for label, policy in controllers.items():
        fixed, stepper = closed_loop_fixed_point(walk, policy, guess)
        if fixed is None:
            rows.append([label, "no period-one gait found", "", "", ""])
            continue
        b = basin("biped_envs/CompassGaitWalk-v0", fixed.point, policy, theta, rate, control_steps,
                  max_episode_steps=control_steps + 1)
        basins[label] = (b, fixed.point)
        kick = analysis.smallest_falling_kick(stepper, fixed.point, 5 if fast else 20, 6 if fast else 12)
        rows.append([label, ", ".join(fmt(v) for v in fixed.point),
                     ", ".join(fmt(m, 3) for m in np.sort(np.abs(fixed.eigenvalues))[::-1]), f"{b.mean():.3f}",
                     f"+{kick[0]:.3f} / −{kick[1]:.3f}"])
        key = "ppo" if label.startswith("ppo") else "virtual_gravity"
        section.numbers[f"{key}_spectral_radius"] = fixed.spectral_radius
        section.numbers[f"{key}_basin_fraction"] = float(b.mean())
        section.numbers[f"{key}_theta"] = float(fixed.point[0])
    section.numbers["passive_basin_fraction"] = float(passive_basin.mean())
    fig, axes = plt.subplots(1, len(basins), figsize=(5 * len(basins), 4.2), squeeze=False)
    for ax, (label, (b, z)) in zip(axes[0], basins.items()):
        ax.pcolormesh(rate, theta, b.astype(float), shading="nearest", cmap="Greens", vmin=0, vmax=1)
        ax.plot([z[1]], [z[0]], "r*", markersize=10)
        ax.set_xlabel("post-impact θ̇_st (rad/s)"), ax.set_ylabel("post-impact θ_st (rad)")
        ax.set_title(f"{label}: {100 * b.mean():.1f} % of the grid", fontsize=9)
    fig.suptitle(f"Basins of attraction on the section θ_sw = −θ_st, θ̇_sw = its limit cycle's "
                 f"({n} × {n} starts, batched env, {control_steps} control steps)", fontsize=10)
    fig.tight_layout()
    section.figure(fig, out, "basins.png", "Basins of attraction of the passive walker and two closed-loop "
                   "controllers (green: converges to the limit cycle, red star)")
    section.table(["walker", "limit cycle (θ_st, θ̇_st, θ̇_sw)", "|eigenvalues| of the step map",
                   "basin (fraction of the grid)", "θ̇_st kick that leaves it (rad/s, +fwd / −back)"], rows)
    section.text("The step map of any controller is `biped_envs.analysis.env_stepper(env, policy)` (any object "
                 "with SB3's `predict`); its fixed point and eigenvalues come from `find_fixed_point`, the basin "
                 "from `analysis.basin_of_attraction` (one batched env, one start per env via "
                 "`reset(options={\"init_state\": states})`), the kick from `analysis.smallest_falling_kick`: the "
                 "smallest change of the stance rate just after a heel strike after which the walker falls within "
                 "the next steps (bisection). Rules that remember (the `thesis` rule) need their memory carried "
                 "through the batch and are not in the table.")
    n = section.numbers
    if "ppo_spectral_radius" in n and "virtual_gravity_spectral_radius" in n:
        section.text(f"Why one recovers and the other does not: the PPO policy's step map contracts a perturbation "
                     f"to {n['ppo_spectral_radius']:.3f} of itself per step (virtual gravity: "
                     f"{n['virtual_gravity_spectral_radius']:.3f}, the passive gait's own rate, since the rule only "
                     f"replaces the slope), and its basin covers {100 * n['ppo_basin_fraction']:.1f} % of the grid "
                     f"against {100 * n['virtual_gravity_basin_fraction']:.1f} %: virtual gravity corrects nothing, "
                     "it inherits the passive walker's narrow basin on level ground. PPO walks its own gait "
                     f"(post-impact θ_st = {n['ppo_theta']:.3f}), far from the thesis' one.")


def rest_push_table(half_angle: float = 0.2) -> list[list[str]]:
    params = CompassGaitParams()
    p = params.as_array()
    rows = []
    for torque in (20.0, 25.0, 30.0, 35.0, 38.0, 40.0, 45.0, 60.0, 100.0):
        s = wk.new_walker_state()
        s[TH_ST], s[TH_SW] = -half_angle, half_angle
        s[wk.MODE] = wk.REST
        u = np.zeros(N_INPUT)
        u[U_TRAILING_ANKLE] = -torque
        x = s[:8].copy()
        ffy = rest_reactions(x, u, p)[1]
        wk.walker_step(s, u, p, 0.01, 0.01)
        mode = ("single", "push_off", "rest", "fallen")[int(s[wk.MODE])]
        reason = wk.FALL_REASONS[int(s[wk.FALL_REASON])]
        rows.append([f"{torque:g}", f"{ffy:.1f}", mode + (f" ({reason})" if reason else ""), f"{s[wk.STEPS]:.0f}"])
    return rows


def investigations(section: Section, out: Path, fast: bool) -> None:
    from biped_envs.reproduce.passive import passive_fixed_point
    from biped_envs.reproduce.zmp_readings import zmp_readings

    params = CompassGaitParams()
    phi = math.radians(4.0)
    z4 = passive_fixed_point(phi).point
    scale = 1 / math.sqrt(math.cos(phi))
    section.text("**1. The virtual-slope gait (ch. 4.2.1).** Turning gravity by φ makes the level walker the passive "
                 f"walker of slope φ exactly: (θ_st, θ̇_st, θ̇_sw) = ({fmt(z4[0])}, {fmt(z4[1])}, {fmt(z4[2])}) at "
                 "4°, the printed rates differing in the third decimal. Asano and Yamakita's virtual gravity adds a "
                 "field g tan φ along the ground to the real gravity: the total field is g / cos φ at the angle φ, "
                 f"the same gait on a time scale √cos φ, rates × {scale:.6f}: ({fmt(z4[0])}, {fmt(z4[1] * scale)}, "
                 f"{fmt(z4[2] * scale)}) — all four printed digits (−0.2989, 0.2989, 1.1413, 0.2167). It is now "
                 "`formulation=\"asano\"` of the `virtual_gravity` rule (the default stays `\"slope\"`); the table of "
                 "the virtual-slope section has both limit cycles of the rule itself.")
    ka = 7500.0  # the ankle spring of the example (its hip spring, 5000, does not enter the first instant)
    th1, dth1 = THESIS_VIRTUAL_SLOPE_STATE[0], THESIS_VIRTUAL_SLOPE_STATE[2]
    inertia = params.hip_mass * params.leg_length ** 2 + params.leg_mass * (params.leg_com ** 2
                                                                             + params.leg_length ** 2)
    ca = 2 * math.sqrt(ka * inertia)
    tau = -ka * th1 - ca * dth1
    weight = params.total_mass * params.gravity
    section.text(f"**2. The spring-damper example (ch. 3.7 / 4.2.2).** With Ka = {ka:g} N·m/rad and critical damping "
                 f"Ca = 2 √(Ka I) = {ca:.0f} N·m·s/rad (I = {inertia:.2f} kg·m² about the ankle), the ankle law at "
                 f"the 4° gait's post-impact state gives τ = −Ka θ − Ca θ̇ = {tau:.0f} N·m: the centre of pressure "
                 f"−τ / N would be {-tau / weight:.1f} m from the ankle of a 0.30 m foot. Every reading with the "
                 "printed magnitudes keeps torques of this size, so the stance foot tips in the first control step; "
                 "the surface of Fig. 4.6b (section above) shows that over 1000–10000 N·m/rad nothing walks. Read as "
                 "the thesis simulated it, with the stance foot pinned and the ZMP judged afterwards, the walker "
                 "takes no step either, with the printed stiffnesses or scaled down 10–1000× (the table of the "
                 "spring-damper section): the stiff springs hold it standing, the soft ones let it fall. The "
                 "printed example is a spring-damper whose stiffness is ~100× what a 20 kg, 1 m walker can carry on "
                 "its foot; a reading that walks would need other units or a different law, which the thesis does "
                 "not give. Not reproduced.")
    section.text(zmp_readings(fast))
    on = params.toe_length * weight / 2 / (1 - params.toe_length / (2 * params.leg_length * math.sin(0.2)))
    section.text(f"**4. Eq. 5.1.** See the friction section: the printed formula gives 0.098 N·m at α = 0.2, the "
                 f"statics {on:.2f} N·m (closed form r (W/2) / (1 − r / (2 L sin α)), asserted in "
                 "tests/test_rest_push.py). The printed formula lets the masses' gravity moment about the rear ankle "
                 "help the foot, but with a pinned ankle and a massless foot that moment is carried by the leg, not "
                 "by the foot, and it keeps the rear load at W/2, while the push moves load onto the rear foot. "
                 "Thesis error.")
    section.text("**5. Rule 1's large push.** Standing at ±0.2 rad, a constant rear-ankle push τ unloads the front "
                 f"foot at τ = W L sin α = {weight * params.leg_length * math.sin(0.2):.2f} N·m. Until now "
                 "`walker._leave_rest` checked the front foot's unloading before the rear centre of pressure passing "
                 "the toe: beyond 39 N·m it put the walker on its *flat* rear foot, whose single-support dynamics "
                 "drive the released front foot back into the ground (θ̈_st + θ̈_sw > 0 up to about 60 N·m): the "
                 "heel-strike guard, at zero, fired at once, the zero-speed impact brought the walker back to rest, "
                 "and it stood still, neither moving nor falling. A rear foot whose centre of pressure would pass its "
                 "toe cannot stay flat whatever the front foot does, so that test now comes first, and the four-bar "
                 "(rear foot on its toe) decides whether the front foot lifts. After one 10 ms control step:")
    section.table(["push τ (N·m)", "front R_y at rest (N)", "phase after 10 ms", "steps counted"],
                  rest_push_table())
    section.text("From 24 N·m the heel rises (push-off); from about 30 N·m the four-bar lifts the front foot "
                 "(`lift_off`, rule 1's \"lift-off of the front foot\"); no torque leaves the walker at rest any more "
                 "(tests/test_rest_push.py, 0–390 N·m). A front foot off the ground with the rear foot on its toe is "
                 "a phase the model does not have, so it ends the episode as a fall.")
    section.text("**6. Friction angles (ch. 5.1.3).** atan 0.8 = 38.66° (printed 38°, truncated); atan 0.23 = "
                 "12.95° (printed 16°, which would need μ = 0.287): a thesis error for steel.")

"""Step-map analysis beyond the thesis (basins, closed-loop limit cycles) and the investigation of the claims that
were not reproduced before (issue 17, items 1–6)."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np

import rule_baselines
from biped_envs import step_map
from biped_envs.models import walker as wk
from biped_envs.models.compass_gait import (
    N_INPUT,
    TH_ST,
    TH_SW,
    U_TRAILING_ANKLE,
    rest_reactions,
)
from biped_envs.models.params import CompassGaitParams
from biped_envs.reproduce.page import Section, fmt
from biped_envs.tasks import THESIS_PASSIVE_STATE, THESIS_VIRTUAL_SLOPE_STATE

PPO_RUNS = Path(__file__).resolve().parents[2] / "trained_agents" / "ppo"


def controllers(walk, fast: bool) -> dict[str, tuple[object, dict]]:
    """label → (policy, ``step_map.analyse``'s keyword arguments) of the section's table: the passive walker of the
    thesis' 3° slope, the two walking rules, and the PPO agents of ``trained_agents/`` for CompassGaitWalk and,
    trained under pushes, CompassGaitRecover (``fast``: the first Walk seed only)."""
    from agents.policies import load_ppo
    from biped_envs.reproduce.passive import THESIS_SLOPE

    passive_guess = np.array(THESIS_PASSIVE_STATE)[[0, 2, 3]]
    chosen = {"passive, 3° slope": (None, {"slope": THESIS_SLOPE, "guess": passive_guess}),
              "rule:thesis": (rule_baselines.make("thesis", walk), {}),
              "rule:virtual_gravity": (rule_baselines.make("virtual_gravity", walk, slope=math.radians(4.0)), {})}
    runs = sorted(PPO_RUNS.glob("CompassGaitWalk-v0_seed*"))[:1] if fast else \
        sorted(PPO_RUNS.glob("CompassGaitWalk-v0_seed*")) + sorted(PPO_RUNS.glob("CompassGaitRecover-v0_seed*"))
    for run in runs:
        chosen[f"ppo:{run.name}"] = (load_ppo(run), {})
    return chosen


def key(label: str) -> str:
    """The section's ``numbers`` prefix of a controller: passive, thesis, virtual_gravity, ppo_walk_seed<k>,
    ppo_recover_seed<k>."""
    if label.startswith("ppo:"):
        task, seed = label.removeprefix("ppo:CompassGait").split("-v0_")
        return f"ppo_{task.lower()}_{seed}"
    return label.split(",")[0].removeprefix("rule:")


def bound(value: float) -> str:
    return "> max" if math.isinf(value) else f"{value:.3g}"


def why(results: list[step_map.StepMapResult]) -> str:
    """Per controller, what its eigenvalues, basin and falling push say about its recovery, from the numbers."""
    from biped_envs.reproduce.passive import passive_fixed_point
    from biped_envs.tasks import RecoverTask, WalkTask

    rho_4 = passive_fixed_point(math.radians(4.0)).spectral_radius
    recover, walk_noise = RecoverTask(), WalkTask().reset_noise_scale
    found = [r for r in results if r.fixed is not None]
    thesis = next((r for r in found if r.label == "rule:thesis"), None)
    widest = max(found, key=lambda r: r.basin_fraction).label if found else None
    walk_ppo = [r for r in found if r.label.startswith("ppo:CompassGaitWalk")]
    walk_basin = np.mean([r.basin_fraction for r in walk_ppo]) if walk_ppo else math.nan
    walk_back = np.mean([r.push[1] for r in walk_ppo]) if walk_ppo else math.nan
    lines = []
    for r in results:
        if r.fixed is None:
            lines.append(f"- **{r.label}**: no period-one gait (the walker falls or Newton finds none).")
            continue
        rho, frac = r.moduli[0], 100 * r.basin_fraction
        strides = math.log(0.01) / math.log(rho) if 0 < rho < 1 else math.inf
        leading = r.fixed.eigenvalues[np.argmax(np.abs(r.fixed.eigenvalues))]
        pair = "a complex pair: the error turns from stride to stride as it shrinks" if abs(
            leading.imag) > 1e-6 * rho else "real"
        head = (f"- **{r.label}**: |λ|max = {rho:.3f} ({pair}; a small error shrinks to 1 % in {strides:.1f} "
                f"strides), basin {frac:.1f} % of the grid, falling push +{bound(r.push[0])} / −{bound(r.push[1])} "
                "N. ")
        if r.label.startswith("passive"):
            body = ("The reference: no control, the slope feeds what the heel strike takes; nothing but the "
                    "passive dynamics pulls an error back.")
        elif r.label == "rule:virtual_gravity":
            body = (f"It replaces the slope by a virtual one and nothing else: its step map is the passive walker's "
                    f"of 4° (|λ|max {rho_4:.4f} from the analytic stepper; the rule's torque is held over each "
                    "control step), with the passive walker's narrow basin. It corrects no error of its own: a "
                    "backward push takes the kinetic energy the walker needs to vault over its stance leg and "
                    "nothing gives it back, so a small one fells it.")
        elif r.label == "rule:thesis":
            body = (f"The hip servoes the swing leg to a fixed step angle, so the next heel strike lands at nearly "
                    f"the same angle whatever the start (the other two eigenvalues are {r.moduli[1]:.3f} and "
                    f"{r.moduli[2]:.3f}), and the stance ankle regulates the energy to a target, pushing while "
                    "short of it and damping while above: what is left of an error is the energy's, corrected "
                    "within a stride or two. That feedback acts far from the gait too, hence "
                    + ("the widest basin of the table" if widest == r.label else "a wide basin")
                    + "; a backward push fells it once it stops the walker short of vaulting over its stance leg"
                    + (" (a forward one does not, up to the scan's maximum)." if math.isinf(r.push[0]) else "."))
        elif "Recover" in r.label:
            body = (f"Trained under pushes of {recover.push_force_range[0]:g}–{recover.push_force_range[1]:g} N for "
                    f"{recover.push_duration:g} s (the Recover task), here on the same level walker without them: "
                    f"its basin is {r.basin_fraction / walk_basin:.2f} × and its backward falling push "
                    f"{r.push[1] / walk_back:.2f} × the mean of the Walk-trained seeds'. The pushes of its training "
                    "put it in the states far from the gait that a Walk agent never sees, and it learned to come "
                    "back from them.")
        else:
            body = (f"Its own short, slow gait (θ_st = {r.fixed.point[0]:.3f}) contracts near the cycle at "
                    f"{rho / thesis.moduli[0]:.2f} × the thesis rule's rate, but it was trained from starts within "
                    f"±{walk_noise:g} of the thesis gait: away from the states it learned from, nothing holds it; "
                    f"its basin is {r.basin_fraction / thesis.basin_fraction:.2f} × the thesis rule's, its backward "
                    f"falling push {r.push[1] / thesis.push[1]:.2f} ×. Small eigenvalues are a local property; "
                    "recovery from a push is a global one, which the basin and the falling push measure."
                    if thesis is not None else "")
        lines.append(head + body)
    lines.append(f"\nThe Recover task pushes with {recover.push_force_range[0]:g}–{recover.push_force_range[1]:g} N "
                 f"for {recover.push_duration:g} s at random times: a controller that a smaller push at the heel "
                 "strike fells cannot pass it (docs/results: Recover).")
    return "\n".join(lines)


def step_maps(section: Section, out: Path, fast: bool) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    grid = 10 if fast else 20
    settings = {"grid": grid, "control_steps": 250 if fast else 600, "points": 8 if fast else 16, "rounds": 2}
    walk = gym.make(step_map.WALK_ID)
    results = [step_map.analyse(label, policy, **settings, **kwargs)
               for label, (policy, kwargs) in controllers(walk, fast).items()]
    walk.close()
    rows = []
    for r in results:
        n = section.numbers
        k = key(r.label)
        if r.fixed is None:
            rows.append([r.label, "no period-one gait found", "", "", "", ""])
            continue
        n.update({f"{k}_spectral_radius": float(r.moduli[0]), f"{k}_basin_fraction": r.basin_fraction,
                  f"{k}_theta": float(r.fixed.point[0]), f"{k}_residual": r.fixed.residual,
                  f"{k}_eig_step_change": r.eigenvalue_step_change,
                  f"{k}_push_forward": r.push[0], f"{k}_push_backward": r.push[1],
                  f"{k}_kick_forward": r.kick[0], f"{k}_kick_backward": r.kick[1]})
        rows.append([r.label, ", ".join(fmt(v) for v in r.fixed.point),
                     ", ".join(fmt(m, 3) for m in r.moduli) + f" ({r.eigenvalue_step_change:.0e})",
                     f"{r.basin_fraction:.3f}", f"+{bound(r.kick[0])} / −{bound(r.kick[1])}",
                     f"+{bound(r.push[0])} / −{bound(r.push[1])}"])
    found = [r for r in results if r.basin is not None]
    cols = min(3, len(found))
    fig, axes = plt.subplots(-(-len(found) // cols), cols, figsize=(4.6 * cols, 3.9 * -(-len(found) // cols)),
                             squeeze=False)
    for ax in axes.flat[len(found):]:
        ax.remove()
    for ax, r in zip(axes.flat, found):
        ax.pcolormesh(r.rate, r.theta, r.basin.astype(float), shading="nearest", cmap="Greens", vmin=0, vmax=1)
        ax.plot([r.fixed.point[1]], [r.fixed.point[0]], "r*", markersize=10)
        ax.set_xlabel("post-impact θ̇_st (rad/s)"), ax.set_ylabel("post-impact θ_st (rad)")
        ax.set_title(f"{r.label}: {100 * r.basin_fraction:.1f} % of the grid", fontsize=9)
    fig.suptitle(f"Basins of attraction on the section θ_sw = −θ_st, θ̇_sw = its limit cycle's ({grid} × {grid} "
                 f"starts, batched env, {settings['control_steps']} control steps)", fontsize=10)
    fig.tight_layout()
    section.figure(fig, out, "basins.png", "Basins of attraction of the passive walker and the closed-loop "
                   "controllers (green: back on the limit cycle, red star, within 1e-2)")
    section.table(["controller", "limit cycle (θ_st, θ̇_st, θ̇_sw)",
                   "|eigenvalues| of the step map (change with a 10× smaller step)", "basin (fraction of the grid)",
                   "θ̇_st kick that fells it (rad/s, +fwd / −back)",
                   f"hip push that fells it (N for {results[0].push_duration:g} s, +fwd / −back)"], rows)
    section.text("`biped_envs.step_map.analyse(label, policy)` does it for any controller with SB3's `predict` on "
                 "CompassGaitWalk (the passive walker: no policy, on a 3° slope): the fixed point of the stride map "
                 "`analysis.env_stepper` by Newton (|P(z*) − z*| < 1e-9) after 30 strides towards it, the "
                 "eigenvalues of its Jacobian by central differences of 1e-4 (in brackets, how much their moduli "
                 "change with a step of 1e-5: the difference quotient has settled; the env's map is smooth to about "
                 "1e-9, which a step of 1e-6 would turn into errors of 1e-3), the basin in one batched env "
                 "(one start per env; a controller's memory, SB3's `state`, is carried through the batch; back within "
                 "1e-2 of the cycle), and the "
                 "smallest falling perturbations at the limit cycle's heel strike: a change of θ̇_st, and a "
                 "horizontal push on the hip held for 0.1 s (the Recover task's duration), each by two batched "
                 f"scans of the magnitude ({settings['points']} values per side each; the walker must still be "
                 f"walking after {settings['control_steps']} control steps). '> max': nothing up to 2 rad/s or "
                 "150 N fells it (the falling magnitudes need not form an interval: `step_map.smallest_falling`). "
                 "The same table for the agents of the rules-vs-PPO experiment is in "
                 "[../results/README.md](../results/README.md).")
    section.text("Why one controller recovers and another does not (|λ|max: how fast an error dies; the basin and "
                 "the falling push: how large an error can be):\n\n" + why(results))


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

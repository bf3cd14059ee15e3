"""Run every rule on every env it may apply to over many seeded episodes, and write the generated report.

    python -m rule_baselines.report                 # docs/rules_report.md and docs/rules_report.csv
    python -m rule_baselines.report --episodes 10   # a quicker look

Five parts: the rules × envs table (success, distance, speed, cost of transport, falls by reason, ZMP
violations, slips; the `thesis` rule also as printed, without our extensions, beside ours); the push-off onset
torque from rest against the ankle limit on each walker's feet (why rule 1 cannot start most of the knee and torso
walkers' Start stances); the `thesis` rule started from rest at each
stance width, beside the width its own gait strikes at (where a Recover task's full stop leaves it); the
virtual-slope walker's ZMP range against φ = 1°…5° (thesis Fig. 4.5); and the spring-damper walker's walking and
ZMP range over a grid of ankle and hip stiffnesses (thesis Fig. 4.6).
Every number in the report comes from this script; the file is never edited by hand.
"""

from __future__ import annotations

import argparse
import csv
import math
import platform
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401
import rule_baselines
from biped_envs import analysis
from biped_envs.evaluation import format_falls, run_episode, run_episodes, summarise
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import StartTask
from rule_baselines.model_view import ModelView

ANALYTIC_ENVS = [f"biped_envs/CompassGait{task}-v0" for task in ("Passive", "Walk", "Start", "Recover")]
MUJOCO_ENVS = [f"biped_envs/{walker}Walker{task}-v0" for walker in ("Footed", "Knee", "Torso")
               for task in ("Walk", "Start", "Recover")]
THESIS_TARGETS = {"Start": 0.9, "Recover": 0.8}
AS_PRINTED = "thesis (as printed)"


def registered_envs() -> list[str]:
    return [env_id for env_id in ANALYTIC_ENVS + MUJOCO_ENVS if env_id in gym.registry]


#: The rules of the table, each with its default parameters, and the thesis' composite rule as printed (ch. 7.1.1
#: without our extensions, rule_baselines.thesis.EXTENSIONS): (label, rule, parameters).
TABLE_RULES = [(name, name, {}) for name in rule_baselines.RULES] + [(AS_PRINTED, "thesis", {"extensions": ()})]


def rules_table(episodes: int) -> list[dict]:
    rows = []
    for env_id in registered_envs():
        for label, name, params in TABLE_RULES:
            records = run_episodes(env_id, lambda env, name=name, params=params: rule_baselines.make(
                name, env, **params), range(episodes))
            rows.append({"rule": label, "env": env_id, **summarise(records)})
    return rows


def push_off_onsets(half_angles=(0.18, 0.20, 0.22, 0.24, 0.26, 0.28, 0.30, 0.32), margin: float = 0.8) -> list[dict]:
    """Per Start env: the rear-ankle torque at which a push-off from rest lifts the rear heel (rule 1's onset, the
    rear centre of pressure at the toe), alone and with the front ankle pressing its heel (``margin`` of the way);
    and the fraction of the Start task's stance half-angles (uniform) where 1.05 × the assisted onset, what the
    `thesis` rule commands, is within the ankle's torque limit."""
    rows = []
    low, high = StartTask().stance_half_angle_range
    grid = np.linspace(low, high, 141)
    for env_id in [e for e in registered_envs() if e.endswith("Start-v0")]:
        env = gym.make(env_id)
        params, limit = env.unwrapped.params, float(env.unwrapped.torque_limits[2])
        env.close()
        view = ModelView(params)

        def onsets(alpha: float) -> tuple[float, float]:
            obs = np.zeros(8)
            obs[0], obs[1], obs[6] = -alpha, alpha, 1.0
            view.load(obs)
            return -view.push_off_onset_torque(), -view.push_off_onset_torque(view.heel_assist_torque(margin))

        startable = float(np.mean([1.05 * onsets(a)[1] <= limit for a in grid]))
        rows.append({"env": env_id, "toe": params.toe_length, "heel": params.ankle_from_heel, "limit": limit,
                     "onsets": [onsets(a) for a in half_angles], "half_angles": half_angles,
                     "startable": startable})
    return rows


def strike_half_angles(env_id: str, episodes: int = 5) -> np.ndarray:
    """|θ_st| just after each heel strike of the ``thesis`` rule's gait on ``env_id``: the stance half-angle a
    full stop (Recover) leaves the walker in."""
    env = gym.make(env_id)
    policy = rule_baselines.make("thesis", env)
    angles = []

    def note_strike(_, info) -> None:
        if info["heel_strike"]:
            angles.append(abs(float(info["post_impact_state"][0])))

    for seed in range(episodes):
        run_episode(env, policy, seed, on_step=note_strike)
    env.close()
    return np.array(angles)


def restarts_from_rest(half_angles=tuple(round(0.10 + 0.01 * i, 2) for i in range(21))) -> list[dict]:
    """Per MuJoCo Start env: the ``thesis`` rule started at rest on both feet at each stance half-angle (its
    outcome: ``ok`` or the fall reason), beside the half-angles at which its Walk gait strikes the ground."""
    rows = []
    for env_id in [e for e in MUJOCO_ENVS if e.endswith("Start-v0") and e in gym.registry]:
        outcomes = []
        for alpha in half_angles:
            env = gym.make(env_id, init_state=np.array([-alpha, alpha, 0.0, 0.0]))
            record = run_episode(env, rule_baselines.make("thesis", env), seed=0)
            env.close()
            outcomes.append("ok" if record.success else (record.fall_reason or "stood"))
        strikes = strike_half_angles(env_id.replace("Start", "Walk"))
        rows.append({"env": env_id, "half_angles": half_angles, "outcomes": outcomes,
                     "strikes": np.percentile(strikes, [10, 50, 90]) if strikes.size else None})
    return rows


def virtual_slope_zmp(slopes_deg=(1, 2, 3, 4, 5), steps: int = 20) -> list[dict]:
    """Each virtual slope started on its own limit cycle (the passive one of that slope), as the thesis does."""
    rows = []
    for deg in slopes_deg:
        phi = math.radians(deg)
        guess = analysis.state_to_section(np.array([-0.3, 0.3, 1.14, 0.22]))
        fixed = analysis.find_fixed_point(analysis.compass_gait_stepper(CompassGaitParams(slope=phi)), guess)
        env = gym.make("biped_envs/CompassGaitWalk-v0", init_state=analysis.section_to_state(fixed.point),
                       max_episode_steps=int(steps * 1.2 / 0.01))
        policy = rule_baselines.make("virtual_gravity", env, slope=phi)
        record = run_episode(env, policy, seed=0)
        rows.append({"slope_deg": deg, "steps": record.steps_taken, "fell": record.fall_reason or "no",
                     "zmp_min_cm": 100 * record.zmp_range[0], "zmp_max_cm": 100 * record.zmp_range[1],
                     "speed": record.mean_speed, "cot": record.cot, "sin_phi": math.sin(phi)})
    return rows


def spring_damper_grid(ankle=(0.0, 1.0, 10.0, 100.0, 1000.0, 7500.0), hip=(5.0, 10.0, 20.0, 50.0, 200.0, 5000.0),
                       seconds: float = 10.0) -> list[dict]:
    """A long foot (1 m) so that the walker does not fall on the ZMP: the range is measured, then compared with
    the 0.30 m foot (±0.15 m); torque limits raised to 10 kN·m so that the springs act as written."""
    rows = []
    for ka in ankle:
        for kh in hip:
            env = gym.make("biped_envs/CompassGaitWalk-v0", foot_length=1.0, max_hip_torque=1e4,
                           max_ankle_torque=1e4, max_episode_steps=int(seconds / 0.01))
            record = run_episode(env, rule_baselines.make("spring_damper", env, ankle_stiffness=ka,
                                                          hip_stiffness=kh), seed=0)
            inside = record.zmp_range[0] >= -0.15 and record.zmp_range[1] <= 0.15
            walks = record.steps_taken >= 10 and not record.fall_reason
            rows.append({"ankle_stiffness": ka, "hip_stiffness": kh, "steps": record.steps_taken, "walks": walks,
                         "fell": record.fall_reason or "no", "zmp_min_cm": 100 * record.zmp_range[0],
                         "zmp_max_cm": 100 * record.zmp_range[1], "inside_030_foot": inside,
                         "mean_power_w": record.positive_work / record.duration, "speed": record.mean_speed})
    return rows


def _fmt(value, digits=3) -> str:
    if isinstance(value, float):
        return "–" if math.isnan(value) else f"{value:.{digits}f}"
    return str(value)


def write_report(out: Path, episodes: int) -> None:
    started = time.time()
    table = rules_table(episodes)
    onsets = push_off_onsets()
    restarts = restarts_from_rest()
    slopes = virtual_slope_zmp()
    grid = spring_damper_grid()
    elapsed = time.time() - started
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out.with_suffix(".csv"), "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=["rule", "env", "episodes", "success_rate", "distance",
                                                    "mean_speed", "cot", "falls", "zmp_violations", "slip_rate"])
        writer.writeheader()
        for row in table:
            writer.writerow({**row, "falls": format_falls(row["falls"])})
    lines = [
        "# The thesis' rules on the biped_envs environments",
        "",
        f"Generated by `python -m rule_baselines.report --episodes {episodes}` in {elapsed:.0f} s on "
        f"{platform.machine()} ({platform.python_version()}); do not edit by hand. Seeds 0…{episodes - 1} per "
        "cell; each rule with its default parameters. CSV beside this file.",
        "",
        "## Every rule on every env",
        "Success as the task defines it (biped_envs.tasks); distance (m) and mean speed (m/s) of the hip; COT the",
        "median mechanical cost of transport of the episodes that travelled; ZMP violations the mean fraction of",
        "control steps whose centre of pressure was outside the support polygon; slips the fraction of episodes",
        "in which a contact left its friction cone.",
        "",
        "| rule | env | success | distance | speed | COT | falls | ZMP viol. | slips |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in table:
        lines.append(f"| {row['rule']} | {row['env'].split('/')[1]} | {row['success_rate']:.2f} | "
                     f"{row['distance']:.2f} | {row['mean_speed']:.2f} | {_fmt(row['cot'])} | "
                     f"{format_falls(row['falls'])} | {row['zmp_violations']:.3f} | {row['slip_rate']:.2f} |")
    lines += ["", "### The composite `thesis` controller against the targets", ""]
    for row in table:
        task = row["env"].split("/")[1].removesuffix("-v0")
        for suffix, target in THESIS_TARGETS.items():
            if row["rule"] == "thesis" and task.endswith(suffix):
                verdict = "meets" if row["success_rate"] >= target else "falls short of"
                lines.append(f"- {task}: success {row['success_rate']:.2f}, {verdict} the {target:.0%} target.")
    lines += [
        "",
        "### The thesis' rule as printed beside ours",
        "`thesis (as printed)` is ch. 7.1.1's rules 1 and 2 with the guidelines, none of our extensions",
        "(`rule_baselines.make(\"thesis\", env, extensions=())`); `thesis` has the walker's default extensions",
        "(`rule_baselines.thesis.EXTENSIONS`; docs/rules/thesis_extensions.md says what each answers). On the knee",
        "and torso walkers both run with the knee gait that makes those walkers' legs straight.",
        "",
        "| env | as printed: success | falls | ours: success | falls |",
        "| --- | --- | --- | --- | --- |",
    ]
    by_cell = {(row["rule"], row["env"]): row for row in table}
    for env_id in dict.fromkeys(row["env"] for row in table):
        printed, ours = by_cell[(AS_PRINTED, env_id)], by_cell[("thesis", env_id)]
        lines.append(f"| {env_id.split('/')[1]} | {printed['success_rate']:.2f} | {format_falls(printed['falls'])} | "
                     f"{ours['success_rate']:.2f} | {format_falls(ours['falls'])} |")
    lines += [
        "",
        "## Starting from rest: the push-off onset against the ankle limit",
        "Rule 1 lifts the rear heel when the rear centre of pressure reaches the toe: −τ = toe · N_rear, and pushing",
        "loads the rear foot further ((N_front − N_rear)·d = τ_front + τ_rear at rest, 2d the stance width). The",
        "torque this takes (N·m, magnitude) at each stance half-angle α, alone / with the front ankle pressing 80 % of",
        "the way to its heel (the `thesis` rule's heel assist), and the share of the Start task's stances where",
        "1.05 × the assisted onset is inside the ankle limit. Below α = asin(toe / L) the onset lifts the front",
        "foot instead, and the weight shift onto the front foot needs its centre of pressure L sin α behind the",
        "ankle: on a foot whose heel is shorter than its toe (Table 6.1's, on the knee and torso walkers: 0.10 m",
        "heel, 0.20 m toe) no stance with heel < L sin α < toe can start with rule 1 alone. There the `thesis`",
        "rule first steps the front foot out to a wider stance (its re-step) and then pushes off.",
        "",
        "| env | toe (m) | heel (m) | limit (N·m) | " + " | ".join(f"α = {a:.2f}" for a in onsets[0]["half_angles"])
        + " | startable |",
        "| --- | --- | --- | --- | " + " | ".join("---" for _ in onsets[0]["half_angles"]) + " | --- |",
    ]
    for row in onsets:
        cells = " | ".join(f"{alone:.1f} / {assisted:.1f}" for alone, assisted in row["onsets"])
        lines.append(f"| {row['env'].split('/')[1]} | {row['toe']:.2f} | {row['heel']:.2f} | {row['limit']:.0f} | "
                     f"{cells} | {row['startable']:.2f} |")
    lines += [
        "",
        "### The `thesis` rule started from rest at each stance half-angle (MuJoCo walkers)",
        "Standing still on both feet at half-angle α (`init_state` (−α, α, 0, 0), 10 s): `ok` (the Start task's",
        "success) or the fall. Beside it the half-angle of the rule's own Walk gait just after its heel strikes",
        "(10th / 50th / 90th percentile over 5 episodes): a Recover task's full stop leaves the walker standing",
        "at that stance, so its restarts run at those widths.",
        "",
        "| env | gait strikes at α | " + " | ".join(f"{a:.2f}" for a in restarts[0]["half_angles"]) + " |"
        if restarts else "",
        "| --- | --- | " + " | ".join("---" for _ in restarts[0]["half_angles"]) + " |" if restarts else "",
    ]
    for row in restarts:
        strikes = "–" if row["strikes"] is None else " / ".join(f"{q:.3f}" for q in row["strikes"])
        lines.append(f"| {row['env'].split('/')[1]} | {strikes} | " + " | ".join(row["outcomes"]) + " |")
    lines += [
        "",
        "## Virtual slope: ZMP range against φ (thesis Fig. 4.5)",
        "Each slope starts on its own limit cycle. The ZMP here is the exact centre of pressure, −τ_ankle / N; it",
        "stays behind the ankle because the virtual-gravity ankle torque always pitches the walker forward. The",
        "thesis' eq. 4.7 adds the gravity moment of the legs to the ankle torque and reports a range symmetric",
        "about the ankle (−8.7 to 8.9 cm at 4°); that formula is not the centre of pressure. COT equals sin φ:",
        "the actuators supply what the slope would.",
        "",
        "| φ (°) | steps | fell | ZMP min (cm) | ZMP max (cm) | speed (m/s) | COT | sin φ |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in slopes:
        lines.append(f"| {row['slope_deg']} | {row['steps']} | {row['fell']} | {row['zmp_min_cm']:.1f} | "
                     f"{row['zmp_max_cm']:.1f} | {row['speed']:.3f} | {row['cot']:.4f} | {row['sin_phi']:.4f} |")
    lines += [
        "",
        "## Springs and dampers: where (Ka, Kh) walks with the ZMP inside a 0.30 m foot (thesis Fig. 4.6)",
        "Critical damping, hip rest angle P = 0.6 rad; a 1 m foot so that the range can be measured; 10 s from the",
        "Walk task's start; the thesis' own example is Ka = 7500, Kh = 5000. \"Walks\" means ≥ 10 steps without a fall.",
        "",
        "| Ka (N·m/rad) | Kh (N·m/rad) | steps | fell | walks | ZMP min (cm) | ZMP max (cm) | inside ±15 cm "
        "| mean power (W) | speed (m/s) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in grid:
        lines.append(f"| {row['ankle_stiffness']:.0f} | {row['hip_stiffness']:.0f} | {row['steps']} | "
                     f"{row['fell']} | {'yes' if row['walks'] else 'no'} | {_fmt(row['zmp_min_cm'], 1)} | {_fmt(row['zmp_max_cm'], 1)} | "
                     f"{'yes' if row['inside_030_foot'] else 'no'} | {row['mean_power_w']:.1f} | "
                     f"{row['speed']:.2f} |")
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {out} and {out.with_suffix('.csv')} in {elapsed:.0f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=50, help="seeded episodes per rule and env")
    parser.add_argument("--out", type=Path, default=Path("docs/rules_report.md"))
    args = parser.parse_args()
    if args.episodes < 1:
        parser.error("--episodes must be >= 1")
    write_report(args.out, args.episodes)


if __name__ == "__main__":
    main()

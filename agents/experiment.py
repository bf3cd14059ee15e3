"""The rules-vs-PPO experiment of docs/results/: the sweep ``sweeps/results.yml``, then a report of its finished
trials.

    python train.py sweep sweeps/results.yml                         # train and evaluate every trial, then report
    python -m agents.experiment sweeps/results.yml                   # the report alone, from the finished trials
    python -m agents.experiment sweeps/results.yml --kept            # the report from the committed agents
    python -m agents.experiment sweeps/results.yml --summarise-only  # only rewrite docs/results/README.md
    python -m agents.experiment sweeps/results.yml --kept --step-maps-only  # only the step maps, then the summary

The sweep file's ``report`` section: ``out`` (the report's folder), ``episodes`` (per policy and training seed),
``push_forces`` (the success-against-push curve of the Recover tasks) and ``keep`` (a folder). With ``keep``, each
finished learner is copied as the RL Zoo's trained-agents collection does, to ``<keep>/<algo>/<env>_seed<k>/``
(``model.zip``, ``vecnormalize.npz``, ``config.yml`` and the training logs the report reads:
``eval/evaluations.npz``, ``wallclock.csv``), and the report evaluates the copies, so that
``python -m agents.evaluate`` reproduces every number without retraining.

On the analytic tasks of ``STEP_MAP_TASKS`` the report also analyses each rule and each training seed with
``biped_envs.step_map.analyse`` (limit cycle, eigenvalues of the step map, basin, the push that fells it) into
``<task>/step_maps.csv``, a table of the summary.
"""

from __future__ import annotations

import argparse
import csv
import fnmatch
import json
import shutil
import sys
import time
from pathlib import Path

from agents.evaluate import evaluate
from agents.sweep import Sweep, check_keys, load_sweep, read_results, training_seconds

REPORT_KEYS = ("out", "episodes", "push_forces", "keep")
#: Tasks whose controllers the report analyses with biped_envs.step_map (the analytic walker, no disturbances).
STEP_MAP_TASKS = ("CompassGaitWalk",)
STEP_MAP_COLUMNS = ("controller", "theta_st", "dtheta_st", "dtheta_sw", "residual", "eig1", "eig2", "eig3",
                    "eig_step_change", "basin_fraction", "kick_forward", "kick_backward", "push_forward",
                    "push_backward")
KEPT_FILES = ("model.zip", "vecnormalize.npz", "config.yml", "wallclock.csv", "eval/evaluations.npz")


def report_folder(sweep: Sweep) -> Path:
    return Path((sweep.report or {}).get("out", sweep.out / "report"))


def task_name(env_id: str) -> str:
    return env_id.split("/")[-1].removesuffix("-v0")


def kept_dir(keep: Path | str, algo: str, env_id: str, seed: int) -> Path:
    return Path(keep) / algo / f"{env_id.split('/')[-1]}_seed{seed}"


def keep_agent(run: Path, target: Path) -> None:
    for name in KEPT_FILES:
        (target / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(run / name, target / name)


def task_policies(sweep: Sweep, env_id: str, finished: set[str], kept: bool) -> list[str]:
    """The policies of one task for agents.evaluate: its rules, and per learner configuration (algo, budget,
    hyperparameters) the run folders of its seeds: the finished trials (copied to ``keep`` first, if set), or with
    ``kept`` the copies already there."""
    keep = (sweep.report or {}).get("keep")
    trials = [t for t in sweep.trials if t.env_id == env_id]
    rules = [t.controller for t in trials if t.is_rule]
    configs: dict[tuple, list[str]] = {}
    for trial in trials:
        if trial.is_rule:
            continue
        run = kept_dir(keep, trial.controller, env_id, trial.seed) if keep else sweep.folder(trial)
        if kept:
            if not (run / "model.zip").exists():
                continue
        elif trial.id not in finished:
            continue
        elif keep:
            keep_agent(sweep.folder(trial), run)
        key = (trial.controller, trial.budget, json.dumps(trial.hyperparams, sort_keys=True))
        configs.setdefault(key, []).append(str(run))
    return rules + [f"{algo}:{','.join(runs)}" for (algo, _, _), runs in configs.items()]


def write_step_maps(folder: Path, env_id: str, policies: list[str], env_kwargs: dict, **settings) -> Path:
    """``folder/step_maps.csv``: ``biped_envs.step_map.analyse`` (with ``settings``) of each rule and each
    training seed of ``policies`` (agents.evaluate's specs) on ``env_id``."""
    import gymnasium as gym

    from agents.policies import parse_policy
    from biped_envs import step_map

    env = gym.make(env_id, **env_kwargs)
    rows = []
    for spec in map(parse_policy, policies):
        runs = [None] if spec.kind == "rule" else spec.runs
        for run in runs:
            label = spec.label if run is None else f"{spec.algo}:{run.name}"
            rows.append(step_map.analyse(label, spec.build(env, run), env_id, **settings, **env_kwargs).row())
    env.close()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "step_maps.csv"
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, STEP_MAP_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return path


def build_report(sweep: Sweep, command: str, kept: bool = False, envs: str | None = None,
                 step_maps_only: bool = False) -> Path:
    """Evaluate every task of the sweep (or those whose env ID matches the glob ``envs``) with agents.evaluate into
    ``report.out`` (``step_maps_only``: only the step maps of ``STEP_MAP_TASKS``); write the summary there (with
    the tasks evaluated before, too)."""
    report = sweep.report or {}
    check_keys(report, REPORT_KEYS, "report")
    learners = [(t.controller, t.env_id, t.seed) for t in sweep.trials if not t.is_rule]
    if "keep" in report and len(set(learners)) < len(learners):
        raise ValueError("report.keep: the kept agents' layout holds one configuration per algo, env and seed; "
                         "this sweep has several (budgets or a grid)")
    if kept and "keep" not in report:
        raise ValueError("kept: the sweep file's report has no keep folder")
    out = report_folder(sweep)
    out.mkdir(parents=True, exist_ok=True)
    finished = {row["trial"] for row in read_results(sweep) if row["status"] == "ok"}
    timing_file = out / "timings.json"
    timings = json.loads(timing_file.read_text()) if timing_file.exists() else {}
    # The commands that made the results, in order; running one again supersedes its earlier run.
    timings["commands"] = [c for c in timings.get("commands", []) if c != command] + [command]
    timings["trials"] = {"finished": len(finished), "total": len(sweep.trials), "sweep": str(sweep.path)}
    chosen = [e for e in sweep.env_ids if envs is None or fnmatch.fnmatchcase(e, envs)]
    if not chosen:
        raise ValueError(f"envs: no env ID of {sweep.path} matches {envs!r}")
    for env_id in chosen:
        env_kwargs = {json.dumps(t.env_kwargs, sort_keys=True) for t in sweep.trials if t.env_id == env_id}
        if len(env_kwargs) > 1:
            raise ValueError(f"report: the trials of {env_id} have different env_kwargs {sorted(env_kwargs)}; a "
                             "report compares controllers on one env")
        policies, kwargs = task_policies(sweep, env_id, finished, kept), json.loads(env_kwargs.pop())
        if not step_maps_only:
            started = time.time()
            evaluate(env_id, policies, episodes=int(report.get("episodes", 50)), out=out / task_name(env_id),
                     env_kwargs=kwargs, push_forces=report.get("push_forces") if "Recover" in env_id else None)
            timings.setdefault(env_id, {})["evaluate"] = time.time() - started
            print(f"{env_id}: evaluated in {time.time() - started:.0f} s", flush=True)
        if task_name(env_id).split("-v")[0] in STEP_MAP_TASKS:  # the task in any version
            started = time.time()
            write_step_maps(out / task_name(env_id), env_id, policies, kwargs)
            timings.setdefault(env_id, {})["step_maps"] = time.time() - started
            print(f"{env_id}: step maps in {time.time() - started:.0f} s", flush=True)
        timing_file.write_text(json.dumps(timings, indent=1))
    path = write_summary(out, command, sweep.env_ids)
    print(f"wrote {path}")
    return path


def _read_csv(path: Path) -> list[dict]:
    if not path.exists():
        return []
    with open(path) as handle:
        return list(csv.DictReader(handle))


def write_summary(out: Path, command: str, env_ids: list[str]) -> Path:
    """docs/results/README.md: one row per task from the per-task reports, with the training wall times."""
    timings = json.loads((out / "timings.json").read_text()) if (out / "timings.json").exists() else {}
    commands = timings.get("commands", [command])
    lines = ["# Rules against PPO", "", "Generated by " + ", then ".join(f"`{c}`" for c in commands) +
             "; per-task reports, plots, CSVs and videos in the folders beside this file. Success: mean with a "
             "95 % bootstrap CI; for PPO also the IQM over training seeds.", ""]
    trials = timings.get("trials", {})
    if trials and trials["finished"] < trials["total"]:
        lines += [f"**Partial:** {trials['finished']} of the sweep's {trials['total']} trials had finished; "
                  f"`python train.py sweep {trials['sweep']}` runs the rest (finished trials are not redone) and the "
                  "command above then reports them all.", ""]
    lines += ["| task | policy | success | PPO IQM (seeds) | speed (m/s) | COT | falls |",
              "| --- | --- | --- | --- | --- | --- | --- |"]
    reach_lines, step_map_lines = [], []
    for env_id in env_ids:
        if env_id not in timings:
            continue
        folder = out / task_name(env_id)
        for row in _read_csv(folder / "summary.csv"):
            success = f"{float(row['success']):.2f} [{float(row['success_low']):.2f}, {float(row['success_high']):.2f}]"
            iqm = "–" if row["iqm"] in ("", "nan") else \
                f"{float(row['iqm']):.2f} [{float(row['iqm_low']):.2f}, {float(row['iqm_high']):.2f}]"
            cot = "–" if row["cot"] in ("", "nan") else f"{float(row['cot']):.3f}"
            lines.append(f"| [{folder.name}]({folder.name}/report.md) | {row['policy']} | {success} | {iqm} | "
                         f"{float(row['mean_speed']):.2f} | {cot} | {row['falls']} |")
        for row in _read_csv(folder / "time_to_rule_success.csv"):
            steps = ("– (no rule succeeds)" if not float(row["target"]) > 0 else
                     "not reached" if row["timesteps"] in ("", "nan") else f"{float(row['timesteps']):.0f}")
            wall = "–" if row["seconds"] in ("", "nan") else f"{float(row['seconds']):.0f}"
            total = training_seconds(Path(row["run_path"]))
            total = "–" if total is None else f"{total:.0f}"
            levelled = {"True": "yes", "False": "no"}.get(row.get("plateaued", ""), "–")
            run = Path(row["run_path"])
            reach_lines.append(f"| {folder.name} | {run.parent.name}/{run.name} | {float(row['target']):.2f} | "
                               f"{steps} | {wall} | {float(row['budget_timesteps']):.0f} | {levelled} | {total} |")
        for row in _read_csv(folder / "step_maps.csv"):
            step_map_lines.append(step_map_line(folder.name, row))
    if reach_lines:
        lines += ["", "## How long PPO takes to reach the best rule's success rate", "",
                  "Timesteps and training wall time (on the machine that trained it, shared with the trials beside it) "
                  "at the first "
                  "periodic evaluation (10 episodes) whose success rate reached the best rule's; the budget is the "
                  "run's length; levelled off: its evaluation success has plateaued by the criterion of "
                  "agents/plateau.py (which, when the sweep asks for it, also ends training).", "",
                  "| task | agent | rule success | timesteps | wall (s) | budget (timesteps) | levelled off | "
                  "run wall time (s) |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- |"] + reach_lines
    if step_map_lines:
        lines += ["", "## Step maps: limit cycle, eigenvalues, basin, and the push that fells each controller", "",
                  ("`biped_envs.step_map.analyse` of each rule and training seed above on its task's env (section: "
                  "just after a heel strike, z = (θ_st, θ̇_st, θ̇_sw)): the period-one gait, the moduli of the "
                  "step map's eigenvalues (a perturbation shrinks by |λ|max per stride), the fraction of a 30 × 30 "
                  "grid of post-impact (θ_st, θ̇_st) that returns to the gait, and the smallest θ̇_st kick and "
                  "0.1 s hip push at the heel strike after which it falls within 1000 control steps (> max: none "
                  "up to 2 rad/s, 150 N). Why they differ: [../thesis/README.md](../thesis/README.md), section "
                  "*Beyond the thesis: basins of attraction and closed-loop step maps*."), "",
                  ("| task | controller | limit cycle (θ_st, θ̇_st, θ̇_sw) | eigenvalue moduli | basin | "
                  "kick (rad/s, +fwd / −back) | push (N, +fwd / −back) |"),
                  "| --- | --- | --- | --- | --- | --- | --- |"] + step_map_lines
    path = out / "README.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def step_map_line(task: str, row: dict) -> str:
    """One row of the summary's step-map table from a row of ``step_maps.csv``."""
    def bound(name: str) -> str:
        value = float(row[name])
        return "> max" if value == float("inf") else f"{value:.3g}"

    if row["theta_st"] in ("", "nan"):
        return f"| {task} | {row['controller']} | no period-one gait | | | | |"
    cycle = ", ".join(f"{float(row[c]):.4f}" for c in ("theta_st", "dtheta_st", "dtheta_sw"))
    moduli = ", ".join(f"{float(row[c]):.3f}" for c in ("eig1", "eig2", "eig3"))
    return (f"| {task} | {row['controller']} | {cycle} | {moduli} | {float(row['basin_fraction']):.3f} | "
            f"+{bound('kick_forward')} / −{bound('kick_backward')} | +{bound('push_forward')} / "
            f"−{bound('push_backward')} |")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("sweep", type=Path, nargs="?", default=Path("sweeps/results.yml"), help="the sweep file")
    parser.add_argument("--kept", action="store_true", help="evaluate the agents in the report's keep folder")
    parser.add_argument("--summarise-only", action="store_true", help="only rewrite the summary README.md")
    parser.add_argument("--step-maps-only", action="store_true",
                        help="only the step maps of the analytic tasks (no evaluation), then the summary")
    parser.add_argument("--envs", default=None, metavar="GLOB", help="evaluate only these tasks, e.g. "
                        "'biped_envs/CompassGait*' (the summary keeps the tasks evaluated before)")
    args = parser.parse_args(argv)
    sweep = load_sweep(args.sweep)
    command = " ".join(["python -m agents.experiment", *(sys.argv[1:] if argv is None else argv)])
    if args.summarise_only:
        print(f"wrote {write_summary(report_folder(sweep), command, sweep.env_ids)}")
        return
    try:
        build_report(sweep, command, args.kept, args.envs, args.step_maps_only)
    except ValueError as error:
        parser.error(str(error))


if __name__ == "__main__":
    main()

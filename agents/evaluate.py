"""Rules and learned policies side by side on the same env, the same seeds and the same metrics.

    python -m agents.evaluate --env biped_envs/CompassGaitRecover-v0 \\
        --policies rule:thesis "ppo:runs/CompassGaitRecover-v0_ppo_seed*" --episodes 50 --out docs/eval/recover

Writes to ``--out``: ``report.md`` (the table and the plots), ``episodes.csv`` (every episode), ``summary.csv``
(every number of the table), ``success_vs_push.csv`` (Recover tasks), PNG plots (learning curves, success
against push magnitude, gait phase portraits, ZMP traces) and one MP4 per policy.

Statistics: a PPO configuration is trained with several seeds; its success is the interquartile mean (IQM)
over seeds and the mean, each with a 95 % stratified-bootstrap confidence interval (rliable, Agarwal et al.
2021). A rule is one deterministic controller; its interval is a bootstrap over episodes.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import shutil
import sys
import time
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np

import rule_baselines
from agents import plots
from agents.plateau import PlateauStop
from agents.policies import PolicySpec, model_and_run, parse_policy
from agents.runfolder import check_env_id
from biped_envs.evaluation import EpisodeRecord, format_falls, run_episode, run_episodes, summarise

BOOTSTRAP_REPS = 2000


def interval(scores: np.ndarray, aggregate: str) -> tuple[float, float, float]:
    """(point, low, high) of the mean or IQM of ``scores`` (one row per run) with rliable's bootstrap."""
    from rliable import library as rly
    from rliable import metrics

    func = {"mean": metrics.aggregate_mean, "iqm": metrics.aggregate_iqm}[aggregate]
    matrix = np.asarray(scores, dtype=float).reshape(-1, 1)
    if matrix.shape[0] == 1:
        value = float(matrix[0, 0])
        return value, value, value
    with warnings.catch_warnings():  # arch deprecates the RandomState that rliable hands it
        warnings.simplefilter("ignore", FutureWarning)
        point, ci = rly.get_interval_estimates({"p": matrix}, lambda x: np.array([func(x)]), reps=BOOTSTRAP_REPS,
                                               random_state=np.random.RandomState(0))
    return float(point["p"][0]), float(ci["p"][0, 0]), float(ci["p"][1, 0])


def evaluate_policy(spec: PolicySpec, env_id: str, seeds, env_kwargs: dict,
                    trace_first: bool = False) -> list[list[EpisodeRecord]]:
    """Episodes per run: one list for a rule, one per training seed for PPO; with ``trace_first`` the first
    episode of the first run keeps its trace."""
    runs = [None] if spec.kind == "rule" else spec.runs
    return [run_episodes(env_id, lambda env, run=run: spec.build(env, run), seeds, env_kwargs,
                         trace_first=trace_first and index == 0)
            for index, run in enumerate(runs)]


def success_statistics(spec: PolicySpec, per_run: list[list[EpisodeRecord]]) -> dict:
    if spec.kind == "rule":
        scores = np.array([r.success for r in per_run[0]], dtype=float)
        mean = interval(scores, "mean")
        return {"success": mean[0], "success_low": mean[1], "success_high": mean[2], "iqm": math.nan,
                "iqm_low": math.nan, "iqm_high": math.nan, "runs": 1}
    rates = np.array([np.mean([r.success for r in records]) for records in per_run])
    mean, iqm = interval(rates, "mean"), interval(rates, "iqm")
    return {"success": mean[0], "success_low": mean[1], "success_high": mean[2], "iqm": iqm[0],
            "iqm_low": iqm[1], "iqm_high": iqm[2], "runs": len(per_run)}


def learning_curve(run: Path) -> dict | None:
    """EvalCallback's success rate against timesteps and training wall time, if the run logged them."""
    path = model_and_run(run)[1] / "eval" / "evaluations.npz"
    if not path.exists():
        return None
    data = np.load(path)
    steps = data["timesteps"]
    success = data["successes"].mean(axis=1) if "successes" in data else np.full(len(steps), np.nan)
    seconds = np.full(len(steps), np.nan)
    clock = path.parent.parent / "wallclock.csv"
    if clock.exists():
        table = np.loadtxt(clock, delimiter=",", skiprows=1, ndmin=2)
        if len(table):
            seconds = np.interp(steps, table[:, 0], table[:, 1])
    return {"timesteps": steps, "success": success, "seconds": seconds}


def time_to_reach(curve: dict, target: float) -> tuple[float, float]:
    """First (timesteps, seconds) at which the evaluation success reached ``target``; NaN if never, or if the target
    is no success at all (nothing to reach)."""
    if not target > 0.0:
        return math.nan, math.nan
    reached = np.nonzero(curve["success"] >= target - 1e-9)[0]
    if len(reached) == 0:
        return math.nan, math.nan
    return float(curve["timesteps"][reached[0]]), float(curve["seconds"][reached[0]])


def has_plateaued(curve: dict) -> bool:
    """Whether the evaluation success of ``curve`` (``learning_curve``) has levelled off by the criterion that stops
    training (``agents.plateau.PlateauStop``'s defaults, at any length of run); not if success was not logged."""
    success = np.asarray(curve["success"], dtype=float)
    if not len(success) or not np.all(np.isfinite(success)):
        return False
    return PlateauStop(min_timesteps=0).reached(curve["timesteps"], success)


def success_vs_push(specs, env_id: str, forces, episodes: int, env_kwargs: dict) -> list[dict]:
    rows = []
    for force in forces:
        kwargs = {**env_kwargs, "push_force_range": (float(force), float(force))}
        for spec in specs:
            per_run = evaluate_policy(spec, env_id, range(episodes), kwargs)
            rates = [np.mean([r.success for r in records]) for records in per_run]
            rows.append({"policy": spec.label, "push_force": float(force), "success": float(np.mean(rates)),
                         "success_std_over_runs": float(np.std(rates))})
    return rows


def record_video(spec: PolicySpec, env_id: str, env_kwargs: dict, folder: Path, name: str, seed: int) -> Path:
    """One episode of the policy through Gymnasium's RecordVideo; returns the MP4's path."""
    env = gym.wrappers.RecordVideo(gym.make(env_id, render_mode="rgb_array", **env_kwargs), str(folder),
                                   name_prefix=name, disable_logger=True)
    run_episode(env, spec.build(env), seed)
    env.close()
    return folder / f"{name}-episode-0.mp4"


def _safe(label: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in label)[:80]


def _count(name: str, value, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return value


def _make_env(env_id: str, kwargs: dict, what: str) -> gym.Env:
    try:
        return gym.make(env_id, **kwargs)
    except (TypeError, ValueError) as error:
        raise ValueError(f"{what}: {error}") from None


def check_arguments(env_id: str, policies: list[str], episodes: int, env_kwargs, push_forces, push_episodes: int,
                    first_seed: int, transfer: bool) -> list[PolicySpec]:
    """Every argument of ``evaluate``, before any work: the env and its kwargs build, every push force is a
    finite magnitude the env takes, every policy loads and was trained for this env (or ``transfer``, with spaces
    that fit). Returns the policies, loaded."""
    check_env_id(env_id)
    _count("episodes", episodes, 1)
    _count("push_episodes", push_episodes, 1)
    _count("first_seed", first_seed, 0)
    if not isinstance(env_kwargs, dict):
        raise ValueError(f"env_kwargs must be a JSON object of env kwargs, got {json.dumps(env_kwargs)}")
    env = _make_env(env_id, env_kwargs, "env_kwargs")
    for force in push_forces or ():
        if isinstance(force, bool) or not isinstance(force, (int, float)) or not math.isfinite(force) or force < 0:
            raise ValueError(f"push forces must be finite magnitudes >= 0 (N), got {force!r}")
        _make_env(env_id, {**env_kwargs, "push_force_range": (float(force), float(force))}, "push forces").close()
    specs = [parse_policy(p) for p in policies]
    if not specs:
        raise ValueError("policies: name at least one (rule:<name> or ppo:<path>)")
    for spec in specs:
        if spec.kind == "rule":
            rule_baselines.make(spec.target, env)
        for policy in spec.load():
            policy.check_env(env_id, env, transfer)
    env.close()
    return specs


def evaluate(env_id: str, policies: list[str], episodes: int = 50, out: Path | str = "runs/eval",
             env_kwargs: dict | None = None, push_forces=None, push_episodes: int = 10, video: bool = True,
             first_seed: int = 10_000, transfer: bool = False) -> Path:
    """Evaluate every policy on ``env_id`` over seeds ``first_seed …``; write the outputs to ``out`` (default
    ``runs/eval`` under the current directory). Every argument is checked first (``check_arguments``; a
    ValueError names the bad one); a PPO policy trained on another env needs ``transfer``. A failed evaluation
    leaves no ``out`` folder it created."""
    started = time.time()
    env_kwargs = {} if env_kwargs is None else env_kwargs
    specs = check_arguments(env_id, policies, episodes, env_kwargs, push_forces, push_episodes, first_seed, transfer)
    out = Path(out)
    created = not out.exists()
    out.mkdir(parents=True, exist_ok=True)
    try:
        _evaluate(specs, env_id, episodes, out, dict(env_kwargs), push_forces, push_episodes, video, first_seed,
                  started)
    except BaseException:
        if created:
            shutil.rmtree(out, ignore_errors=True)
        raise
    return out


def _evaluate(specs: list[PolicySpec], env_id: str, episodes: int, out: Path, env_kwargs: dict, push_forces,
              push_episodes: int, video: bool, first_seed: int, started: float) -> None:
    seeds = range(first_seed, first_seed + episodes)
    summary_rows, episode_rows, traces, curves = [], [], {}, {}
    for spec in specs:
        per_run = evaluate_policy(spec, env_id, seeds, env_kwargs, trace_first=True)
        traces[spec.label] = per_run[0][0].trace
        flat = [r for records in per_run for r in records]
        row = {"policy": spec.label, **summarise(flat), **success_statistics(spec, per_run)}
        summary_rows.append(row)
        for run_index, records in enumerate(per_run):
            episode_rows += [{"policy": spec.label, "run": run_index, **r.as_row()} for r in records]
        if spec.kind == "ppo":
            curves[spec.label] = [(run, c) for run, c in ((run, learning_curve(run)) for run in spec.runs)
                                  if c is not None]
    best_rule = max((r["success"] for r, s in zip(summary_rows, specs) if s.kind == "rule"), default=math.nan)
    reach_rows = []
    for label, run_curves in curves.items():
        for run_index, (run, curve) in enumerate(run_curves):
            steps, seconds = time_to_reach(curve, best_rule)
            reach_rows.append({"policy": label, "run": run_index, "run_path": str(run), "target": best_rule,
                               "timesteps": steps, "seconds": seconds,
                               "budget_timesteps": float(curve["timesteps"][-1]),
                               "plateaued": has_plateaued(curve)})
    push_rows = []
    if push_forces:
        push_rows = success_vs_push(specs, env_id, push_forces, push_episodes, env_kwargs)
        plots.success_vs_push(push_rows, out / "success_vs_push.png")
        _write_csv(out / "success_vs_push.csv", push_rows)
    rule_success = {r["policy"]: r["success"] for r, s in zip(summary_rows, specs) if s.kind == "rule"}
    plots.learning_curves({label: [c for _, c in runs] for label, runs in curves.items()}, rule_success,
                          out / "learning_curves.png")
    plots.phase_portraits(traces, out / "phase_portraits.png")
    plots.zmp_traces(traces, out / "zmp_traces.png")
    videos = {}
    if video:
        for spec in specs:
            videos[spec.label] = record_video(spec, env_id, env_kwargs, out, _safe(spec.label), first_seed).name
    _write_csv(out / "episodes.csv", episode_rows)
    _write_csv(out / "summary.csv", [{**r, "falls": format_falls(r["falls"])} for r in summary_rows])
    if reach_rows:
        _write_csv(out / "time_to_rule_success.csv", reach_rows)
    write_markdown(out / "report.md", env_id, env_kwargs, episodes, first_seed, summary_rows, reach_rows,
                   push_rows, videos, time.time() - started)


def _write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _ci(row: dict, key: str) -> str:
    if not math.isfinite(row[key]):
        return "–"
    return f"{row[key]:.2f} [{row[key + '_low']:.2f}, {row[key + '_high']:.2f}]"


def write_markdown(path: Path, env_id, env_kwargs, episodes, first_seed, summary_rows, reach_rows, push_rows,
                   videos, seconds) -> None:
    lines = [
        f"# {env_id}: rules and PPO",
        "",
        f"{episodes} episodes per policy and training seed (env seeds {first_seed}…{first_seed + episodes - 1}), "
        f"env kwargs {json.dumps(env_kwargs) if env_kwargs else 'default'}; evaluated in {seconds:.0f} s. "
        "Success: mean with a 95 % bootstrap CI (over episodes for a rule, over training seeds for PPO) and, for "
        "PPO, the IQM over seeds. COT: median mechanical cost of transport of the episodes that travelled.",
        "",
        "| policy | runs | success | IQM (seeds) | distance (m) | speed (m/s) | COT | falls | ZMP viol. | slips |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in summary_rows:
        cot = "–" if not math.isfinite(row["cot"]) else f"{row['cot']:.3f}"
        lines.append(f"| {row['policy']} | {row['runs']} | {_ci(row, 'success')} | {_ci(row, 'iqm')} | "
                     f"{row['distance']:.2f} | {row['mean_speed']:.2f} | {cot} | {format_falls(row['falls'])} | "
                     f"{row['zmp_violations']:.3f} | {row['slip_rate']:.2f} |")
    if reach_rows:
        lines += ["", "## Time for PPO to reach the best rule's success rate", "",
                  "From EvalCallback's periodic evaluations during training (their own seeds and episode count). "
                  "Plateaued: by the criterion that ends training at a plateau (agents/plateau.py): the mean "
                  "success of 3 evaluations gained no more than 0.05 over the last 10, or is perfect.",
                  "", "| run | target | timesteps | wall time (s) | budget (timesteps) | plateaued |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for row in reach_rows:
            steps = ("– (no rule succeeds)" if not row["target"] > 0 else
                     "not reached" if not math.isfinite(row["timesteps"]) else f"{row['timesteps']:.0f}")
            wall = "–" if not math.isfinite(row["seconds"]) else f"{row['seconds']:.0f}"
            lines.append(f"| {row['run_path']} | {row['target']:.2f} | {steps} | {wall} | "
                         f"{row['budget_timesteps']:.0f} | {'yes' if row['plateaued'] else 'no'} |")
    lines += ["", "![learning curves](learning_curves.png)", "", "![phase portraits](phase_portraits.png)", "",
              "![ZMP traces](zmp_traces.png)"]
    if push_rows:
        lines += ["", "## Success against push magnitude", "", "![success vs push](success_vs_push.png)", "",
                  "| policy | push (N) | success |", "| --- | --- | --- |"]
        lines += [f"| {r['policy']} | {r['push_force']:.0f} | {r['success']:.2f} |" for r in push_rows]
    if videos:
        lines += ["", "## Videos (one episode each)", ""]
        lines += [f"- {label}: [{name}]({name})" for label, name in videos.items()]
    path.write_text("\n".join(lines) + "\n")


def _json_object(text: str) -> dict:
    try:
        value = json.loads(text)
    except json.JSONDecodeError as error:
        raise argparse.ArgumentTypeError(f"not JSON ({error.msg} at character {error.pos})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object of env kwargs, got {text}")
    return value


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", required=True)
    parser.add_argument("--policies", nargs="+", required=True, help="rule:<name> or ppo:<run or zip>[,...]")
    parser.add_argument("--episodes", type=int, default=50)
    parser.add_argument("--out", type=Path, default=Path("runs/eval"), help="output folder (default: runs/eval)")
    parser.add_argument("--env-kwargs", type=_json_object, default={}, help="JSON object of env kwargs")
    parser.add_argument("--push-forces", type=float, nargs="*", default=None,
                        help="push magnitudes (N) for the success-vs-push curve (Recover tasks)")
    parser.add_argument("--push-episodes", type=int, default=10)
    parser.add_argument("--no-video", action="store_true")
    parser.add_argument("--transfer", action="store_true",
                        help="evaluate PPO policies on an env other than the one they were trained on")
    args = parser.parse_args(argv)
    try:
        out = evaluate(args.env, args.policies, args.episodes, args.out, args.env_kwargs, args.push_forces,
                       args.push_episodes, not args.no_video, transfer=args.transfer)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    print(f"wrote {out / 'report.md'}")


if __name__ == "__main__":
    main()

"""Sweeps: many trials from one YAML file, run in parallel on this machine or on a Ray cluster, resumable.

    python train.py sweep sweeps/results.yml                                   # a process per core
    python train.py sweep sweeps/results.yml --max-concurrent 1                # one trial at a time
    python train.py sweep sweeps/results.yml --backend ray                     # a single-node Ray started for it
    python train.py sweep sweeps/results.yml --backend ray --address auto      # the Ray cluster of this node
    python train.py sweep sweeps/fair.yml --envs 'biped_envs/CompassGait*'     # only these envs' trials

A sweep file (every key but ``envs`` and ``controllers`` optional; ``groups`` lists products that inherit the
top-level keys, so that different envs get different rules or budgets; a group's ``train`` adds to the top-level
one, key by key):

    out: runs/sweeps/tiny            # the sweep folder, from the current directory (default runs/sweeps/<stem>)
    envs: [biped_envs/CompassGaitWalk-v0]
    controllers: [rule:thesis, ppo]  # rule:<name> of rule_baselines, or any algo agents.train.train accepts
    seeds: [0, 1]                    # training seeds of the learners
    budgets: [2048, 1.0e+5]          # timesteps of the learners
    grid: {learning_rate: [3.0e-4, 1.0e-4]}   # hyperparameters of the learners over agents/hyperparams/<algo>.yml
    env_kwargs: {}                   # passed to gym.make, in training and evaluation
    train: {eval_freq: 20000, eval_episodes: 10, checkpoint_freq: 50000, n_envs: 8, vec: dummy,
            plateau: {min_timesteps: 2.0e+5, patience: 10}}   # optional: stop a learner at its plateau
    episodes: 50                     # evaluation episodes of each trial, on env seeds first_seed ...
    first_seed: 10000
    report: {...}                    # optional: agents.experiment builds its report from the finished trials

A learner's trial is one (env, algo, seed, budget, grid point); a rule is one deterministic controller, so it is one
trial per env (seeds, budgets and the grid concern learners). Each trial has a folder ``<out>/trials/<trial>/``: a
learner's is train.py's run folder (config, checkpoints, ``tb/``...), so ``tensorboard --logdir <out>`` shows every
trial; ``attempt.json`` names the process running it; ``result.json``, written atomically last, marks it finished.
A trial that raises or whose process dies is reported and retried once, resuming from its latest checkpoint;
running the sweep again skips the finished trials and resumes the others. Rules run first, then the learners seed
by seed, so that a sweep stopped part-way has every cell with its first seeds. ``<out>/results.csv`` has one row per
finished or failed trial, rewritten atomically as each finishes; the report is built once every trial has finished.
"""

from __future__ import annotations

import argparse
import csv
import fnmatch
import hashlib
import itertools
import json
import multiprocessing
import os
import re
import shutil
import socket
import sys
import threading
import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from agents.plateau import PlateauStop

SWEEP_KEYS = ("out", "envs", "controllers", "seeds", "budgets", "grid", "env_kwargs", "groups", "train", "episodes",
              "first_seed", "report")
GROUP_KEYS = ("envs", "controllers", "seeds", "budgets", "grid", "env_kwargs", "train")
TRAIN_KEYS = ("n_envs", "vec", "eval_freq", "eval_episodes", "checkpoint_freq", "plateau")  # of agents.train.train
COLUMNS = ("trial", "env", "controller", "seed", "budget", "hyperparams", "env_kwargs", "timesteps", "resumed_from",
           "episodes", "success", "return", "train_s", "wall_s", "status", "attempts", "error", "host", "run")
RETRIES = 1  # a failed trial runs once more before the sweep reports it failed
POLL_SECONDS = 5.0  # how often the driver prints the running trials' progress


@dataclass
class Trial:
    """One run: a rule evaluated, or a learner trained for ``budget`` timesteps with ``seed`` and then evaluated."""

    id: str
    env_id: str
    controller: str  # "rule:<name>" or an algo name of agents.train.train
    seed: int | None = None
    budget: int | None = None
    hyperparams: dict = field(default_factory=dict)  # overrides of agents/hyperparams/<algo>.yml
    env_kwargs: dict = field(default_factory=dict)
    train: dict = field(default_factory=dict)  # agents.train.train's TRAIN_KEYS: the sweep's, then its group's

    @property
    def is_rule(self) -> bool:
        return self.controller.startswith("rule:")

    def describe(self) -> dict:
        """The trial's columns of results.csv."""
        return {"trial": self.id, "env": self.env_id, "controller": self.controller, "seed": self.seed,
                "budget": self.budget, "hyperparams": json.dumps(self.hyperparams, sort_keys=True),
                "env_kwargs": json.dumps(self.env_kwargs, sort_keys=True)}


@dataclass
class Sweep:
    path: Path
    out: Path  # absolute: trials may run in other processes, on other machines
    trials: list[Trial]
    episodes: int = 50
    first_seed: int = 10_000
    report: dict | None = None

    def folder(self, trial: Trial) -> Path:
        return self.out / "trials" / trial.id

    @property
    def env_ids(self) -> list[str]:
        return list(dict.fromkeys(t.env_id for t in self.trials))


def _as_list(value, name: str) -> list:
    if not isinstance(value, list) or not value:
        raise ValueError(f"{name} must be a non-empty list, got {value!r}")
    return value


def _mapping(value, where: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"{where} must be a mapping, got {value!r}")
    return value


def check_keys(mapping, allowed, where: str) -> None:
    unknown = sorted(set(_mapping(mapping, where)) - set(allowed))
    if unknown:
        raise ValueError(f"{where}: unknown keys {unknown}; allowed {list(allowed)}")


def _count(value, name: str, minimum: int) -> int:
    """An integer >= minimum; YAML reads 5e5 as a string, so numeric strings are accepted."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number >= {minimum}, got {value!r}") from None
    if number != int(number) or number < minimum:
        raise ValueError(f"{name} must be a whole number >= {minimum}, got {value!r}")
    return int(number)


def trial_id(env_id: str, controller: str, seed: int | None, budget: int | None, hyperparams: dict,
             env_kwargs: dict) -> str:
    """Readable and stable: env, controller, seed and budget, and a hash of the overrides if there are any."""
    parts = [env_id.split("/")[-1], controller.replace(":", "-")]
    if seed is not None:
        parts += [f"seed{seed}", f"t{budget}"]
    if hyperparams or env_kwargs:
        overrides = json.dumps({"hyperparams": hyperparams, "env_kwargs": env_kwargs}, sort_keys=True)
        parts.append(hashlib.sha1(overrides.encode()).hexdigest()[:8])
    return "_".join(parts)


def expand(group: dict, where: str) -> list[Trial]:
    """The trials of one product envs × controllers (× seeds × budgets × grid for the learners)."""
    import gymnasium as gym

    import biped_envs  # noqa: F401  (registers the envs)
    import rule_baselines
    from agents.config import hyperparams_for
    from agents.train import ALGOS

    envs = _as_list(group.get("envs"), f"{where}.envs")
    controllers = _as_list(group.get("controllers"), f"{where}.controllers")
    seeds = [_count(s, f"{where}.seeds", 0) for s in _as_list(group.get("seeds", [0]), f"{where}.seeds")]
    grid = _mapping(group.get("grid") or {}, f"{where}.grid")
    points = [dict(zip(grid, values)) for values in
              itertools.product(*(_as_list(grid[k], f"{where}.grid.{k}") for k in grid))]
    env_kwargs = _mapping(group.get("env_kwargs") or {}, f"{where}.env_kwargs")
    train = _mapping(group.get("train") or {}, f"{where}.train")
    check_keys(train, TRAIN_KEYS, f"{where}.train")
    PlateauStop.from_config(train.get("plateau"))  # a bad criterion fails here, not in every trial
    trials = []
    for env_id in envs:
        if env_id not in gym.registry:
            ours = sorted(name for name in gym.registry if name.startswith("biped_envs/"))
            raise ValueError(f"{where}.envs: unknown env {env_id!r}; biped_envs registers {ours}")
        for controller in controllers:
            if str(controller).startswith("rule:"):
                if controller[5:] not in rule_baselines.RULES:
                    raise ValueError(f"{where}.controllers: rule must be one of {sorted(rule_baselines.RULES)}, "
                                     f"got {controller!r}")
                trials.append(Trial(trial_id(env_id, controller, None, None, {}, env_kwargs), env_id, controller,
                                    env_kwargs=env_kwargs))
                continue
            if controller not in ALGOS:
                raise ValueError(f"{where}.controllers: a controller is rule:<name> or one of {sorted(ALGOS)}, "
                                 f"got {controller!r}")
            if "budgets" not in group:
                raise ValueError(f"{where}.budgets: the learner {controller!r} needs a list of timesteps")
            budgets = [_count(b, f"{where}.budgets", 1) for b in _as_list(group["budgets"], f"{where}.budgets")]
            if grid:
                known = hyperparams_for(env_id, controller)
                missing = sorted(set(grid) - set(known))
                if missing:
                    raise ValueError(f"{where}.grid: {missing} are not {controller} hyperparameters of {env_id}; "
                                     f"known: {sorted(known)}")
            for seed, budget, point in itertools.product(seeds, budgets, points):
                trials.append(Trial(trial_id(env_id, controller, seed, budget, point, env_kwargs), env_id,
                                    controller, seed, budget, point, env_kwargs, train))
    return trials


def load_sweep(path: Path | str) -> Sweep:
    """Read and check a sweep file (ValueError naming the offending key)."""
    path = Path(path)
    spec = yaml.safe_load(path.read_text()) or {}
    check_keys(spec, SWEEP_KEYS, str(path))
    defaults = {key: spec[key] for key in GROUP_KEYS if key in spec}
    groups = _as_list(spec["groups"], "groups") if "groups" in spec else [{}]
    trials = []
    top_train = _mapping(spec.get("train") or {}, "train")
    for index, group in enumerate(groups):
        check_keys(group, GROUP_KEYS, f"groups[{index}]")
        group_train = _mapping(group.get("train") or {}, f"groups[{index}].train")
        trials += expand({**defaults, **group, "train": {**top_train, **group_train}},
                         f"groups[{index}]" if "groups" in spec else str(path))
    ids = [t.id for t in trials]
    repeated = sorted({i for i in ids if ids.count(i) > 1})
    if repeated:
        raise ValueError(f"groups: trials {repeated} appear more than once")
    report = _mapping(spec["report"], "report") if "report" in spec else None
    return Sweep(path=path, out=Path(spec.get("out", Path("runs/sweeps") / path.stem)).resolve(), trials=trials,
                 episodes=_count(spec.get("episodes", 50), "episodes", 1),
                 first_seed=_count(spec.get("first_seed", 10_000), "first_seed", 0),
                 report=report)


# ---- one trial, in a worker process ----

def _write_json(path: Path, data: dict) -> None:
    """Atomically: a reader sees the old file or the new one, never half of one."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data, indent=1))
    os.replace(tmp, path)


def checkpoint_steps(folder: Path) -> int:
    """Timesteps of the run's newest checkpoint (train.py's ``checkpoints/step_<N>.zip``); 0 without one."""
    steps = [int(match[1]) for path in (folder / "checkpoints").glob("step_*.zip")
             if (match := re.fullmatch(r"step_(\d+)\.zip", path.name))]
    return max(steps, default=0)


def training_seconds(folder: Path) -> float | None:
    """Training wall time of a run: the last row of its wallclock.csv (None without one)."""
    path = folder / "wallclock.csv"
    rows = path.read_text().strip().splitlines()[1:] if path.exists() else []
    return float(rows[-1].split(",")[1]) if rows else None


def _one_thread() -> None:
    """One torch and one numba thread per trial: the trials are the parallelism."""
    if "numba" not in sys.modules:  # numba reads it once, on import
        os.environ["NUMBA_NUM_THREADS"] = "1"
    import torch

    torch.set_num_threads(1)


def evaluate_episodes(env_id: str, policy_for, seeds, env_kwargs: dict) -> tuple[list[bool], list[float]]:
    """(success, return) of one deterministic episode per env seed; ``policy_for(env)`` builds the policy."""
    import gymnasium as gym

    from biped_envs.evaluation import run_episode

    env = gym.wrappers.RecordEpisodeStatistics(gym.make(env_id, **env_kwargs), buffer_length=len(seeds))
    policy = policy_for(env)
    successes = [run_episode(env, policy, int(seed)).success for seed in seeds]
    returns = [float(r) for r in env.return_queue]
    env.close()
    return successes, returns


def run_trial(trial: Trial, folder: Path, episodes: int, first_seed: int, train_kwargs: dict, attempt: int = 1,
              previous_error: str = "") -> dict:
    """Train (learners; resuming the run if the folder holds one) and evaluate one trial; write its
    ``result.json`` and return it."""
    _one_thread()
    from agents.config import hyperparams_for
    from agents.policies import parse_policy
    from agents.train import train

    started = time.time()
    folder.mkdir(parents=True, exist_ok=True)
    _write_json(folder / "attempt.json", {"attempt": attempt, "pid": os.getpid(), "host": socket.gethostname(),
                                          "started": started})
    resumed_from = 0
    if trial.is_rule:
        spec = parse_policy(trial.controller)
    else:
        resume = (folder / "config.yml").exists()  # train() resumes from the newest checkpoint
        if resume:
            resumed_from = checkpoint_steps(folder)
        else:  # an attempt that died before writing its config left nothing to resume
            for path in folder.iterdir():
                if path.name != "attempt.json":
                    shutil.rmtree(path) if path.is_dir() else path.unlink()
        hyperparams = {**hyperparams_for(trial.env_id, trial.controller), **trial.hyperparams} \
            if trial.hyperparams else None
        run = train(trial.env_id, trial.controller, timesteps=trial.budget, seed=trial.seed,
                    env_kwargs=trial.env_kwargs, out=folder, resume=resume, hyperparams=hyperparams,
                    **train_kwargs)
        spec = parse_policy(f"{trial.controller}:{run}")
    successes, returns = evaluate_episodes(trial.env_id, spec.build, range(first_seed, first_seed + episodes),
                                           trial.env_kwargs)
    result = {**trial.describe(), "timesteps": None if trial.is_rule else checkpoint_steps(folder),
              "resumed_from": resumed_from,
              "episodes": episodes, "success": sum(successes) / episodes, "return": sum(returns) / episodes,
              "train_s": training_seconds(folder), "wall_s": round(time.time() - started, 3), "status": "ok",
              "attempts": attempt, "error": previous_error, "host": socket.gethostname(), "run": str(folder)}
    _write_json(folder / "result.json", result)
    (folder / "failure.json").unlink(missing_ok=True)
    return result


# ---- the backends: where trials run ----

def _exit_with_driver(driver: int) -> None:
    """Pool initializer: end this worker when the driver dies, so that a killed sweep leaves no trial running that
    its next run would start again in the same folder."""

    def watch() -> None:
        while os.getppid() == driver:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


class LocalBackend:
    """A process per trial (spawned: no state inherited from the driver), each in its own single-worker pool, so
    that a worker that dies breaks only its own trial."""

    def __init__(self, max_concurrent: int | None) -> None:
        self.slots = max_concurrent or os.cpu_count() or 1
        self._context = multiprocessing.get_context("spawn")
        self._pools: dict = {}

    def submit(self, *args):
        pool = ProcessPoolExecutor(1, mp_context=self._context, initializer=_exit_with_driver,
                                   initargs=(os.getpid(),))
        future = pool.submit(run_trial, *args)
        self._pools[future] = pool
        return future

    def wait(self, handles: list, timeout: float) -> list:
        return list(wait_futures(handles, timeout, return_when=FIRST_COMPLETED).done)

    def result(self, handle) -> dict:
        try:
            return handle.result()
        finally:
            self._pools.pop(handle).shutdown(wait=False)

    def close(self) -> None:
        for pool in self._pools.values():
            pool.shutdown(wait=False, cancel_futures=True)


class RayBackend:
    """The same trials as Ray tasks (one CPU each) on the cluster at ``address``, or on a single-node Ray started
    for the sweep. Workers import this checkout (PYTHONPATH) and write to the sweep folder: both must be on a
    filesystem every node shares. Ray's own retries are off: the driver retries, as it does locally, so that the
    first error is reported too."""

    def __init__(self, address: str | None, max_concurrent: int | None) -> None:
        import ray

        self._ray = ray
        root = str(Path(__file__).resolve().parent.parent)
        path = os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH", "")) if p)
        runtime_env = {"env_vars": {"NUMBA_NUM_THREADS": "1", "PYTHONPATH": path}}
        if address:
            ray.init(address=address, runtime_env=runtime_env)
        else:
            ray.init(num_cpus=max_concurrent or os.cpu_count(), include_dashboard=False, runtime_env=runtime_env)
        self.slots = max_concurrent or max(1, int(ray.cluster_resources().get("CPU", 1)))
        self._task = ray.remote(num_cpus=1, max_retries=0)(run_trial)

    def submit(self, *args):
        return self._task.remote(*args)

    def wait(self, handles: list, timeout: float) -> list:
        return self._ray.wait(handles, num_returns=1, timeout=timeout)[0]

    def result(self, handle) -> dict:
        return self._ray.get(handle)

    def close(self) -> None:
        self._ray.shutdown()


BACKENDS = ("local", "ray")


# ---- the driver ----

def read_results(sweep: Sweep) -> list[dict]:
    """The finished (``result.json``) and failed (``failure.json``) trials, in the sweep's order."""
    rows = []
    for trial in sweep.trials:
        for name in ("result.json", "failure.json"):
            path = sweep.folder(trial) / name
            if path.exists():
                rows.append(json.loads(path.read_text()))
                break
    return rows


def write_table(sweep: Sweep) -> Path:
    path = sweep.out / "results.csv"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name("results.csv.tmp")
    with open(tmp, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(read_results(sweep))
    os.replace(tmp, path)
    return path


def _error_text(exc: BaseException) -> str:
    """One line: the exception's type and the last line of its message (a Ray error's message is a traceback)."""
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[-1] if lines else ''}".strip()


def _progress(sweep: Sweep, trial: Trial) -> str | None:
    """'steps/budget, eval success s' of a running learner, read off its run folder."""
    if trial.is_rule:
        return None
    import numpy as np

    folder = sweep.folder(trial)
    try:  # the files grow while the trial runs: a read may catch a line half-written
        rows = (folder / "wallclock.csv").read_text().strip().splitlines()[1:]
        steps = int(rows[-1].split(",")[0]) if rows else 0
    except (OSError, ValueError):
        steps = 0
    line = f"{steps}/{trial.budget} steps"
    try:  # EvalCallback rewrites this one in place
        with np.load(folder / "eval" / "evaluations.npz") as data:
            line += f", eval success {data['successes'][-1].mean():.2f} at {data['timesteps'][-1]}"
    except Exception:
        pass
    return line


def run_sweep(sweep: Sweep, backend: str = "local", address: str | None = None, max_concurrent: int | None = None,
              poll: float = POLL_SECONDS, report: bool = True, log=print, envs: str | None = None) -> list[dict]:
    """Run the sweep's unfinished trials on ``backend`` (only those whose env ID matches the glob ``envs``, if
    given); returns the rows of ``results.csv``."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {list(BACKENDS)}, got {backend!r}")
    if max_concurrent is not None and max_concurrent < 1:
        raise ValueError(f"max_concurrent must be >= 1, got {max_concurrent}")
    finished = {t.id for t in sweep.trials if (sweep.folder(t) / "result.json").exists()}
    # Rules first, then the learners seed by seed: a sweep stopped part-way has every cell with its first seeds.
    order = sorted((t for t in sweep.trials if envs is None or fnmatch.fnmatchcase(t.env_id, envs)),
                   key=lambda t: (not t.is_rule, t.seed or 0))
    if not order:
        raise ValueError(f"envs: no trial of {sweep.path} has an env ID matching {envs!r}")
    pending = deque((t, 1, "") for t in order if t.id not in finished)
    log(f"{sweep.path}: {len(order)} trials, {len(finished & {t.id for t in order})} finished earlier, "
        f"{len(pending)} to run; "
        f"folder {sweep.out}")
    write_table(sweep)
    runner = RayBackend(address, max_concurrent) if backend == "ray" else LocalBackend(max_concurrent)
    running: dict = {}
    shown: dict[str, str] = {}
    try:
        while pending or running:
            while pending and len(running) < runner.slots:
                trial, attempt, error = pending.popleft()
                running[runner.submit(trial, sweep.folder(trial), sweep.episodes, sweep.first_seed,
                                      trial.train, attempt, error)] = (trial, attempt, time.time())
                log(f"start {trial.id}" + (f" (attempt {attempt})" if attempt > 1 else ""))
            for handle in runner.wait(list(running), poll):
                trial, attempt, started = running.pop(handle)
                try:
                    result = runner.result(handle)
                except Exception as exc:  # the trial raised, or its process died
                    error = _error_text(exc)
                    if attempt <= RETRIES:
                        log(f"FAILED {trial.id} (attempt {attempt}): {error}; retrying")
                        pending.appendleft((trial, attempt + 1, error))
                    else:
                        log(f"FAILED {trial.id} (attempt {attempt}): {error}")
                        sweep.folder(trial).mkdir(parents=True, exist_ok=True)
                        _write_json(sweep.folder(trial) / "failure.json",
                                    {**trial.describe(), "wall_s": round(time.time() - started, 3), "status": "failed",
                                     "attempts": attempt, "error": error, "run": str(sweep.folder(trial))})
                else:
                    log(f"done {trial.id}: success {result['success']:.2f}, return {result['return']:.1f} "
                        f"({result['wall_s']:.0f} s)")
                write_table(sweep)
            for trial, _, _ in running.values():
                line = _progress(sweep, trial)
                if line is not None and shown.get(trial.id) != line:
                    shown[trial.id] = line
                    log(f"  {trial.id}: {line}")
    finally:
        runner.close()
    rows = read_results(sweep)
    failed = [r["trial"] for r in rows if r["status"] != "ok"]
    log(f"results: {sweep.out / 'results.csv'}" + (f"; failed (no report): {failed}" if failed else ""))
    if report and sweep.report is not None and not failed and len(rows) == len(sweep.trials):
        from agents.experiment import build_report

        build_report(sweep, f"python train.py sweep {sweep.path}")
    return rows


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="train.py sweep", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("file", type=Path, help="the sweep's YAML file")
    parser.add_argument("--backend", choices=BACKENDS, default="local")
    parser.add_argument("--address", default=None, help="Ray cluster address (ray backend; default: start one)")
    parser.add_argument("--max-concurrent", type=int, default=None,
                        help="trials at a time (default: the cores, or the Ray cluster's CPUs)")
    parser.add_argument("--no-report", action="store_true", help="skip the sweep file's report")
    parser.add_argument("--envs", default=None, metavar="GLOB",
                        help="run only the trials whose env ID matches, e.g. 'biped_envs/CompassGait*'")
    args = parser.parse_args(argv)
    if args.max_concurrent is not None and args.max_concurrent < 1:
        parser.error("--max-concurrent must be >= 1")
    if args.address and args.backend != "ray":
        parser.error("--address needs --backend ray")
    try:
        run_sweep(load_sweep(args.file), args.backend, args.address, args.max_concurrent, report=not args.no_report,
                  envs=args.envs)
    except ValueError as error:
        parser.error(str(error))


if __name__ == "__main__":
    main()

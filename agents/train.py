"""PPO training runs that anyone can reload, resume and evaluate (RL Zoo conventions).

A run folder holds:

| file | what |
| --- | --- |
| ``config.yml`` | env ID, env kwargs, seed, hyperparameters, versions — enough to rerun |
| ``model.zip`` + ``vecnormalize.npz`` | the final policy (weights only) and its observation statistics |
| ``best_model.zip`` + ``best_vecnormalize.npz`` | the best policy by evaluation mean reward, with its statistics |
| ``checkpoints/`` | ``step_N.zip`` + ``step_N_vecnormalize.npz`` + ``step_N.json`` (the logs' state at step N) |
| ``monitor/`` | SB3 ``Monitor`` CSVs of the training envs (with ``is_success``) |
| ``eval/evaluations.npz`` | ``EvalCallback``'s log (rewards, lengths, successes) |
| ``tb/`` | TensorBoard logs |
| ``wallclock.csv`` | training wall time against timesteps |
| ``.lock`` | held (``flock``) by the training that is using the folder |
| ``warm_start.json``, ``cloned_model.zip`` | ``bc_ppo``: the cloning log; the clone PPO started from (+ statistics) |

Checkpoints are taken at the start of the first rollout at or after every ``checkpoint_freq`` steps (and at step 0
and at the end), evaluations at the first step at or after every ``eval_freq`` steps. A resume (``resume=True``)
continues from the newest checkpoint that loads and first cuts every log back to it, so that the folder reads as if
the run had never been interrupted: the evaluations up to the checkpoint are kept, the Monitor rows, TensorBoard
summaries and wall-clock rows after it are dropped, and the clocks go on from the checkpoint's values. Every file is
written atomically (see ``agents.runfolder``, which also says what loading trusts).
"""

from __future__ import annotations

import platform
import shutil
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import stable_baselines3
import torch
import yaml
from stable_baselines3.common.callbacks import EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.evaluation import evaluate_policy
from stable_baselines3.common.monitor import ResultsWriter
from stable_baselines3.common.vec_env import (DummyVecEnv, SubprocVecEnv, VecEnv, VecMonitor, VecNormalize,
                                              sync_envs_normalization)

import biped_envs
from agents import residual, runfolder, warm_start
from agents.config import hyperparams_for, split
from agents.plateau import PlateauStop
from agents.runfolder import ALGOS, Progress, RunFolderError, say
from agents.vec_env import SB3VecEnvAdapter

VEC_ENV_CLASSES = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}
INFO_KEYWORDS = ("is_success",)


class Schedule:
    """Fires once for each multiple of ``every`` steps, at the first call at or after it; starting from a resumed
    step count, the multiples already passed do not fire again."""

    def __init__(self, every: int, start: int = 0) -> None:
        self.every = every
        self.next = (start // every + 1) * every

    def due(self, timesteps: int) -> bool:
        if timesteps < self.next:
            return False
        self.next = (timesteps // self.every + 1) * self.every
        return True


class RunCallback(EvalCallback):
    """EvalCallback on a schedule of timesteps (not of calls, which restart at 0 on a resume), writing its log and
    the best model atomically, plus the wall-clock log and the checkpoints, all carrying on from ``progress``."""

    def __init__(self, eval_env: VecEnv, out: Path, progress: Progress, eval_freq: int, eval_episodes: int,
                 checkpoint_freq: int, model, stop: PlateauStop | None = None) -> None:
        super().__init__(eval_env, n_eval_episodes=eval_episodes, eval_freq=eval_freq, deterministic=True,
                         verbose=0, warn=False)
        self.out = out
        evaluations = progress.evaluations
        self.evaluations_timesteps = list(evaluations["timesteps"])
        self.evaluations_results = list(evaluations["results"])
        self.evaluations_length = list(evaluations["ep_lengths"])
        self.evaluations_successes = list(evaluations["successes"])
        self.best_mean_reward = max((float(np.mean(r)) for r in self.evaluations_results), default=-np.inf)
        self.wallclock = [list(row) for row in progress.wallclock]
        self._seconds_before = progress.seconds
        self._clocks = progress.monitor_clocks
        self._evaluations = Schedule(eval_freq, progress.timesteps)
        self._checkpoints = Schedule(checkpoint_freq, progress.timesteps)
        self._wallclock = Schedule(min(eval_freq, checkpoint_freq), progress.timesteps)
        self._started = time.time()
        self.model = model  # learn() sets it again; the step-0 checkpoint needs it before
        self._stop = stop

    def _on_training_start(self) -> None:
        self._started = time.time()
        for name, _, set_clock in runfolder.monitors(self.training_env):
            set_clock(self._clocks.get(name, 0.0))

    def seconds(self) -> float:
        return self._seconds_before + time.time() - self._started

    def evaluations(self) -> dict[str, list]:
        return {"timesteps": self.evaluations_timesteps, "results": self.evaluations_results,
                "ep_lengths": self.evaluations_length, "successes": self.evaluations_successes}

    def progress(self) -> Progress:
        return Progress(timesteps=int(self.model.num_timesteps), seconds=self.seconds(),
                        monitor_clocks={name: clock() for name, clock, _ in runfolder.monitors(self.training_env)},
                        evaluations=self.evaluations(), wallclock=self.wallclock)

    def checkpoint(self) -> None:
        runfolder.save_checkpoint(self.model, self.out / "checkpoints", self.progress())

    def _on_rollout_start(self) -> None:
        # Between rollouts the weights hold every update so far and the step count is a whole number of
        # rollouts, so a resumed run ends at the same step count as an uninterrupted one.
        if self._checkpoints.due(self.num_timesteps):
            self.checkpoint()

    def _on_step(self) -> bool:
        evaluated = self._evaluations.due(self.num_timesteps)
        if evaluated:
            self.evaluate()
        if self._wallclock.due(self.num_timesteps):
            self.wallclock.append([self.num_timesteps, round(self.seconds(), 3)])
            runfolder.write_wallclock(self.out / "wallclock.csv", self.wallclock)
        return not (evaluated and plateaued(self._stop, self.evaluations()))

    def evaluate(self) -> None:
        """EvalCallback's evaluation, logged the same way (``eval/`` in TensorBoard, ``evaluations.npz``)."""
        if self.model.get_vec_normalize_env() is not None:
            sync_envs_normalization(self.training_env, self.eval_env)
        self._is_success_buffer = []
        rewards, lengths = evaluate_policy(self.model, self.eval_env, n_eval_episodes=self.n_eval_episodes,
                                           deterministic=True, return_episode_rewards=True, warn=False,
                                           callback=self._log_success_callback)
        self.evaluations_timesteps.append(int(self.num_timesteps))
        self.evaluations_results.append([float(r) for r in rewards])
        self.evaluations_length.append([int(n) for n in lengths])
        if self._is_success_buffer:
            self.evaluations_successes.append([bool(s) for s in self._is_success_buffer])
            self.logger.record("eval/success_rate", float(np.mean(self._is_success_buffer)))
        runfolder.write_evaluations(self.out / "eval" / "evaluations.npz", self.evaluations())
        mean_reward = float(np.mean(rewards))
        self.last_mean_reward = mean_reward
        self.logger.record("eval/mean_reward", mean_reward)
        self.logger.record("eval/mean_ep_length", float(np.mean(lengths)))
        self.logger.record("time/total_timesteps", self.num_timesteps, exclude="tensorboard")
        self.logger.dump(self.num_timesteps)
        if mean_reward > self.best_mean_reward:
            self.best_mean_reward = mean_reward
            runfolder.save_policy(self.model, self.out / "best_model.zip")


def plateaued(stop: PlateauStop | None, evaluations: dict) -> bool:
    """Whether a run with these logged evaluations stops before its budget (``agents.plateau``)."""
    if stop is None or len(evaluations["successes"]) != len(evaluations["timesteps"]):
        return False  # no stop asked for, or an env that logs no success
    return stop.reached(evaluations["timesteps"], [np.mean(s) for s in evaluations["successes"]])


def build_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict, monitor_dir: Path | None,
                  vec: str, append_monitor: bool = False, wrapper=None) -> VecEnv:
    """The training (or, without ``monitor_dir``, evaluation) VecEnv; ``append_monitor`` continues the Monitor
    CSVs already in ``monitor_dir`` (a resume cuts them back to its checkpoint first); ``wrapper``: ``env ->
    wrapped env`` applied to every env above its Monitor (residual PPO's)."""
    if wrapper is not None and vec == "batched":
        raise ValueError("vec='batched' steps the walkers in one call (gym.make_vec) and cannot take a per-env "
                         "wrapper (residual_ppo): use vec='dummy' or 'subproc'")
    if vec == "batched":  # the native batched walkers (biped_envs.vector, biped_envs.mujoco_vector)
        batched = SB3VecEnvAdapter(gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                                                **env_kwargs))
        batched.seed(seed)
        if monitor_dir is None:
            return batched
        monitor_dir.mkdir(parents=True, exist_ok=True)
        path = monitor_dir / "batched.monitor.csv"
        monitor = VecMonitor(batched, None, info_keywords=INFO_KEYWORDS)
        # VecMonitor always starts its file anew: give it SB3's appending writer instead.
        monitor.results_writer = ResultsWriter(str(path), header={"t_start": monitor.t_start, "env_id": env_id},
                                               extra_keys=INFO_KEYWORDS,
                                               override_existing=not (append_monitor and path.exists()))
        return monitor
    if vec not in VEC_ENV_CLASSES:
        raise ValueError(f"vec must be one of {sorted(VEC_ENV_CLASSES) + ['batched']}, got {vec!r}")
    # "biped_envs:<id>" makes gym.make import biped_envs first, so the ID resolves in a subprocess worker too
    return make_vec_env(f"biped_envs:{env_id}", n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
                        monitor_dir=None if monitor_dir is None else str(monitor_dir),
                        monitor_kwargs={"info_keywords": INFO_KEYWORDS, "override_existing": not append_monitor},
                        wrapper_class=wrapper, vec_env_cls=VEC_ENV_CLASSES[vec])


def _check_count(name: str, value, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not np.isfinite(value) \
            or value != int(value) or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _cut_logs(out: Path, progress: Progress) -> None:
    """Every log back to the checkpoint's step (see the module docstring)."""
    dropped = sum(runfolder.cut_monitor_log(out / "monitor" / name, clock)
                  for name, clock in progress.monitor_clocks.items())
    if (out / "tb").is_dir():
        runfolder.cut_tensorboard(out / "tb", progress.timesteps)
    runfolder.write_evaluations(out / "eval" / "evaluations.npz", progress.evaluations)
    runfolder.write_wallclock(out / "wallclock.csv", progress.wallclock)
    if dropped:
        say(f"dropped {dropped} Monitor rows logged after step {progress.timesteps}")


def _final_is_written(out: Path, steps: int, normalize: bool, obs_shape) -> bool:
    try:
        if runfolder.read_weights(out / "model.zip").num_timesteps != steps:
            return False
        return not normalize or runfolder.read_stats(out / "vecnormalize.npz", obs_shape)["timesteps"] == steps
    except RunFolderError:
        return False


def train(env_id: str, algo: str = "ppo", timesteps: float | None = None, seed: int = 0,
          env_kwargs: dict | None = None, n_envs: int | None = None, out: Path | str | None = None,
          resume: bool = False, progress_bar: bool = False, eval_freq: int = 20_000, eval_episodes: int = 10,
          checkpoint_freq: int = 50_000, vec: str = "dummy", hyperparams: dict | None = None,
          verbose: int = 0, overwrite: bool = False, plateau: dict | None = None) -> Path:
    """Train ``algo`` on ``env_id``; returns the run folder (default ``runs/<env>_<algo>_seed<seed>`` under the
    current directory). A fresh run refuses a folder that holds a run unless ``overwrite``. With ``resume``
    continue the run in ``out`` from its newest checkpoint that loads up to its configured number of timesteps
    (or ``timesteps``, which then extends it); a finished run is completed (its final files written) or left as
    it is. ``plateau`` (``agents.plateau.PlateauStop``'s keys) stops the run before ``timesteps`` once its
    evaluation success has levelled off; such a run is complete. Raises RunFolderError (a ValueError) for a folder that cannot be used, with what to do about it."""
    eval_freq, eval_episodes = _check_count("eval_freq", eval_freq), _check_count("eval_episodes", eval_episodes)
    checkpoint_freq = _check_count("checkpoint_freq", checkpoint_freq)
    if resume and overwrite:
        raise ValueError("resume and overwrite exclude each other")
    torch.set_num_threads(1)  # small MLPs: threads only contend with the envs on 2 cores
    if resume:
        if out is None:
            raise ValueError("resume needs the run folder (out)")
        out = Path(out)
        runfolder.read_config(out)  # before taking the lock, which would create a missing folder
        with runfolder.locked(out):
            _say_removed(out)
            return _resume(out, timesteps, progress_bar, eval_freq, eval_episodes, checkpoint_freq, verbose)
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {sorted(ALGOS)}, got {algo!r}")
    runfolder.check_env_id(env_id)
    hyperparams = runfolder.check_hyperparams(hyperparams or hyperparams_for(env_id, algo), algo)
    if not isinstance(env_kwargs or {}, dict):
        raise ValueError(f"env_kwargs must be a dict of env kwargs, got {env_kwargs!r}")
    env_kwargs = dict(env_kwargs or {})
    seed = _check_count("seed", seed, minimum=0)
    n_envs = _check_count("n_envs", n_envs if n_envs is not None else hyperparams.get("n_envs", 1))
    total = _check_count("timesteps", float(timesteps if timesteps is not None else hyperparams["n_timesteps"]))
    if vec not in runfolder.VEC_MODES:
        raise ValueError(f"vec must be one of {list(runfolder.VEC_MODES)}, got {vec!r}")
    stop = PlateauStop.from_config(plateau)
    try:  # bad env kwargs fail here, before the folder is touched
        gym.make(env_id, **env_kwargs).close()
    except TypeError as error:
        raise ValueError(f"env_kwargs: {error}") from None
    out = Path(out) if out is not None else Path("runs") / f"{env_id.split('/')[-1]}_{algo}_seed{seed}"
    existing = [name for name in runfolder.RUN_ENTRIES if (out / name).exists()]
    if existing and not overwrite:
        raise RunFolderError(f"{out} already holds a run ({', '.join(existing)}): resume it with --resume, "
                             "replace it with --overwrite, or choose another --out")
    config = {"env_id": env_id, "algo": algo, "seed": seed, "env_kwargs": env_kwargs, "n_envs": n_envs,
              "timesteps": total, "vec": vec, "hyperparams": hyperparams,
              "plateau": None if stop is None else stop.as_config(),
              "versions": {"biped_envs": biped_envs.__version__, "stable_baselines3": stable_baselines3.__version__,
                           "torch": str(torch.__version__), "gymnasium": gym.__version__,
                           "python": platform.python_version()}}
    with runfolder.locked(out):
        for name in existing:
            shutil.rmtree(out / name) if (out / name).is_dir() else (out / name).unlink()
        _say_removed(out)
        try:
            venv, eval_env, model = _build(out, config, None, verbose, append_monitor=False)
            _start_from_rule(out, config, model, venv)
        except BaseException:  # e.g. a hyperparameter PPO refuses: leave no half-made run behind
            for name in runfolder.RUN_ENTRIES:
                shutil.rmtree(out / name, ignore_errors=True) if (out / name).is_dir() else None
            raise
        runfolder.atomic_write_text(out / "config.yml", yaml.safe_dump(config, sort_keys=False))
        _learn(out, venv, eval_env, model, Progress(), (eval_freq, eval_episodes, checkpoint_freq), total,
               progress_bar, resume=False, stop=stop)
    return out


def _say_removed(out: Path) -> None:
    removed = runfolder.remove_temporaries(out)
    if removed:
        say(f"removed {len(removed)} partial files left by an interrupted write: "
            f"{', '.join(str(p.relative_to(out)) for p in removed)}")


def _build(out: Path, config: dict, stats: dict | None, verbose: int, append_monitor: bool):
    """(training env, evaluation env, model) for ``config``; ``stats`` are the VecNormalize statistics to start
    from (None: fresh ones)."""
    run, algo_kwargs = split(config["hyperparams"])
    env_id, n_envs, seed, env_kwargs = config["env_id"], config["n_envs"], config["seed"], config["env_kwargs"]
    wrapper = residual.env_wrapper(run)
    venv = build_vec_env(env_id, n_envs, seed, env_kwargs, out / "monitor", config["vec"], append_monitor, wrapper)
    eval_env = build_vec_env(env_id, 1, seed + 10_000, env_kwargs, None, "dummy", wrapper=wrapper)
    if config["vec"] == "batched":  # EvalCallback syncs VecNormalize through wrappers of the same depth
        eval_env = VecMonitor(eval_env)
    if run.get("normalize"):
        venv = runfolder.normalized(venv, stats, training=True) if stats is not None else \
            VecNormalize(venv, gamma=algo_kwargs.get("gamma", 0.99))
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    model = runfolder.make_model(config, venv)
    model.tensorboard_log, model.verbose = str(out / "tb"), verbose
    return venv, eval_env, model


def _start_from_rule(out: Path, config: dict, model, venv) -> None:
    """The rule-based learners' starting points: the rule itself (residual), or its clone (warm start), which is
    kept beside the run (``bc_ppo:<run>/cloned_model.zip``)."""
    run, _ = split(config["hyperparams"])
    if "residual" in run:
        residual.start_at_rule(model)
    if "warm_start" in run:
        warm_start.pretrain(model, venv, config["env_id"], config["env_kwargs"], run["warm_start"], config["seed"],
                            out)
        runfolder.save_policy(model, out / "cloned_model.zip")


def _learn(out: Path, venv: VecEnv, eval_env: VecEnv, model, progress: Progress, schedule: tuple[int, int, int],
           total: int, progress_bar: bool, resume: bool, stop: PlateauStop | None = None) -> None:
    """Learn from ``progress`` (a fresh ``Progress`` or a resumed checkpoint's) up to ``total`` steps, evaluating
    and checkpointing on ``schedule`` (eval_freq, eval_episodes, checkpoint_freq), then write the last checkpoint
    and the final model and close both envs (``resume``: ``progress`` is a checkpoint's, maybe step 0's, so no
    step-0 checkpoint and no reset of the step count); ``stop`` may end it earlier (``plateaued``); a full disk stops
    it with the last good checkpoint named."""
    callback = RunCallback(eval_env, out, progress, *schedule, model, stop)
    try:
        if not resume:
            callback.checkpoint()  # step 0: a run killed in its first rollout resumes from here
        if total > model.num_timesteps and not plateaued(stop, callback.evaluations()):
            model.learn(total - model.num_timesteps, callback=callback, progress_bar=progress_bar,
                        reset_num_timesteps=not resume, tb_log_name=model.__class__.__name__)
        if model.num_timesteps not in runfolder.checkpoint_steps(out / "checkpoints"):
            callback.checkpoint()
        runfolder.save_policy(model, out / "model.zip")
    except OSError as error:
        if not runfolder.is_disk_full(error):
            raise
        steps = runfolder.checkpoint_steps(out / "checkpoints")
        last = f"checkpoints/step_{steps[0]}" if steps else "none"
        raise RunFolderError(f"disk full while training in {out} at step {model.num_timesteps} ({error}); "
                             f"training stopped, last good checkpoint: {last}; free space and run again with "
                             "--resume") from error
    finally:
        venv.close()
        eval_env.close()


def _resume(out: Path, timesteps, progress_bar: bool, eval_freq: int, eval_episodes: int, checkpoint_freq: int,
            verbose: int) -> Path:
    config = runfolder.read_config(out)
    normalize = bool(config["hyperparams"].get("normalize"))
    # Find the checkpoint on a model of the same shape before touching any log.
    probe = runfolder.make_model(config, DummyVecEnv([lambda: runfolder.model_env(config)] * config["n_envs"]),
                                 seeded=False)
    progress, stats, weights = runfolder.load_newest_checkpoint(out / "checkpoints", probe, normalize)
    probe.get_env().close()
    total = config["timesteps"] if timesteps is None else _check_count("timesteps", float(timesteps))
    # A plateau stop ends the run unless this resume extends its budget (then it runs to the new one).
    stop = None if total > config["timesteps"] else PlateauStop.from_config(config.get("plateau"))
    if total < progress.timesteps:
        raise RunFolderError(f"{out} already has {progress.timesteps} timesteps; timesteps={total} cannot shorten it")
    stopped = plateaued(stop, progress.evaluations)
    if (progress.timesteps >= total or stopped) and _final_is_written(out, progress.timesteps, normalize,
                                                                      probe.observation_space.shape):
        say(f"{out} is complete ({progress.timesteps} timesteps{', stopped at its plateau' if stopped else ''}); "
            "pass more --timesteps to extend it")
        return out
    say(f"resuming {out} from checkpoints/step_{progress.timesteps} ({progress.timesteps} timesteps)")
    _cut_logs(out, progress)
    if total != config["timesteps"]:  # a resume may extend the run; the run can start now
        config["timesteps"] = total
        runfolder.atomic_write_text(out / "config.yml", yaml.safe_dump(config, sort_keys=False))
    venv, eval_env, model = _build(out, config, stats, verbose, append_monitor=True)
    runfolder.load_weights(model, weights, out / "checkpoints" / f"step_{progress.timesteps}.zip")
    _learn(out, venv, eval_env, model, progress, (eval_freq, eval_episodes, checkpoint_freq), total, progress_bar,
           resume=True, stop=stop)
    return out

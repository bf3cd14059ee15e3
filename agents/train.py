"""PPO training runs that anyone can reload, resume and evaluate (RL Zoo conventions).

A run folder holds:

| file | what |
| --- | --- |
| ``config.yml`` | env ID, env kwargs, seed, hyperparameters, versions — enough to rerun |
| ``model.zip`` + ``vecnormalize.pkl`` | the final policy and its observation statistics |
| ``best_model.zip`` + ``best_vecnormalize.pkl`` | the best policy by ``EvalCallback`` (mean reward), with its statistics |
| ``checkpoints/`` | periodic checkpoints, each written atomically, and ``latest.json`` naming the newest |
| ``monitor/`` | SB3 ``Monitor`` CSVs of the training envs (with ``is_success``); appended to on resume |
| ``eval/evaluations.npz`` | ``EvalCallback``'s log (rewards, lengths, successes) |
| ``tb/`` | TensorBoard logs; a resumed run continues the same curves |
| ``wallclock.csv`` | training wall time against timesteps |
| ``warm_start.json``, ``cloned_model.zip`` | ``bc_ppo``: the cloning log; the clone PPO started from (+ statistics) |
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import stable_baselines3
import torch
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback, CallbackList, EvalCallback
from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecMonitor, VecNormalize

import biped_envs
from agents import residual, warm_start
from agents.config import hyperparams_for, split
from agents.vec_env import SB3VecEnvAdapter

# residual_ppo and bc_ppo are PPO with a rule in the loop: their YAML's ``residual`` / ``warm_start`` entries say how.
ALGOS = {"ppo": PPO, "residual_ppo": PPO, "bc_ppo": PPO}
VEC_ENV_CLASSES = {"dummy": DummyVecEnv, "subproc": SubprocVecEnv}


def _atomic_write(path: Path, write) -> None:
    """``write(tmp_path)`` then rename over ``path``: a reader never sees a half-written file."""
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def save_policy(model, vec_env: VecEnv, model_path: Path, stats_path: Path) -> None:
    """Model and VecNormalize statistics, each written atomically."""
    _atomic_write(model_path, model.save)
    if isinstance(vec_env, VecNormalize):
        _atomic_write(stats_path, lambda tmp: vec_env.save(str(tmp)))


class AtomicCheckpointCallback(BaseCallback):
    """Every ``save_freq`` environment steps, save model + statistics atomically and point ``latest.json`` at them."""

    def __init__(self, save_freq: int, directory: Path) -> None:
        super().__init__()
        self.save_freq = max(1, int(save_freq))
        self.directory = directory
        self._last = 0

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last >= self.save_freq:
            self._last = self.num_timesteps
            self.save()
        return True

    def save(self) -> None:
        self.directory.mkdir(parents=True, exist_ok=True)
        stem = f"step_{self.num_timesteps}"
        save_policy(self.model, self.model.get_env(), self.directory / f"{stem}.zip",
                    self.directory / f"{stem}_vecnormalize.pkl")
        latest = {"timesteps": self.num_timesteps, "model": f"{stem}.zip", "vecnormalize": f"{stem}_vecnormalize.pkl"}
        _atomic_write(self.directory / "latest.json", lambda tmp: tmp.write_text(json.dumps(latest)))


class WallClockCallback(BaseCallback):
    """Appends (timesteps, wall seconds of training) to ``wallclock.csv`` every ``every`` steps, so that "time to
    reach a success rate" can be read in wall time. A resumed run carries on from the seconds already logged."""

    def __init__(self, every: int, path: Path) -> None:
        super().__init__()
        self.every = max(1, int(every))
        self.path = path
        self._last = 0
        self._offset = 0.0
        self._started = 0.0

    def _on_training_start(self) -> None:
        if self.path.exists():
            rows = self.path.read_text().strip().splitlines()[1:]
            self._offset = float(rows[-1].split(",")[1]) if rows else 0.0
        else:
            self.path.write_text("timesteps,seconds\n")
        self._started = time.time()
        self._last = self.num_timesteps

    def _on_step(self) -> bool:
        if self.num_timesteps - self._last >= self.every:
            self._last = self.num_timesteps
            with open(self.path, "a") as handle:
                handle.write(f"{self.num_timesteps},{self._offset + time.time() - self._started:.3f}\n")
        return True


class SaveStatsOnBest(BaseCallback):
    """Called by EvalCallback on a new best model: save the VecNormalize statistics that go with it."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.path = path

    def _on_step(self) -> bool:
        env = self.model.get_env()
        if isinstance(env, VecNormalize):
            _atomic_write(self.path, lambda tmp: env.save(str(tmp)))
        return True


def build_vec_env(env_id: str, n_envs: int, seed: int, env_kwargs: dict, monitor_dir: Path | None,
                  vec: str, append_monitor: bool = False, wrapper=None) -> VecEnv:
    """``wrapper``: ``env -> wrapped env`` applied to every env above its Monitor (residual PPO's)."""
    if wrapper is not None and vec == "batched":
        raise ValueError("vec='batched' steps the walkers in one kernel and cannot take a per-env wrapper "
                         "(residual_ppo): use vec='dummy' or 'subproc'")
    if vec == "batched":  # the native batched analytic walkers (biped_envs.vector), one kernel for all envs
        batched = SB3VecEnvAdapter(gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point",
                                                **env_kwargs))
        batched.seed(seed)
        if monitor_dir is None:
            return batched
        monitor_dir.mkdir(parents=True, exist_ok=True)
        path = monitor_dir / "batched.monitor.csv"
        if append_monitor and path.exists():  # VecMonitor cannot append: keep the earlier part beside it
            os.replace(path, monitor_dir / f"batched.{int(time.time())}.monitor.csv")
        return VecMonitor(batched, str(path), info_keywords=("is_success",))
    if vec not in VEC_ENV_CLASSES:
        raise ValueError(f"vec must be one of {sorted(VEC_ENV_CLASSES) + ['batched']}, got {vec!r}")
    return make_vec_env(env_id, n_envs=n_envs, seed=seed, env_kwargs=env_kwargs,
                        monitor_dir=None if monitor_dir is None else str(monitor_dir),
                        monitor_kwargs={"info_keywords": ("is_success",), "override_existing": not append_monitor},
                        wrapper_class=wrapper, vec_env_cls=VEC_ENV_CLASSES[vec])


def _check_run_size(total: int, n_envs: int) -> None:
    if total < 1:
        raise ValueError(f"timesteps must be >= 1, got {total}")
    if n_envs < 1:
        raise ValueError(f"n_envs must be >= 1, got {n_envs}")


def train(env_id: str, algo: str = "ppo", timesteps: float | None = None, seed: int = 0,
          env_kwargs: dict | None = None, n_envs: int | None = None, out: Path | str | None = None,
          resume: bool = False, progress_bar: bool = False, eval_freq: int = 20_000, eval_episodes: int = 10,
          checkpoint_freq: int = 50_000, vec: str = "dummy", hyperparams: dict | None = None,
          verbose: int = 0) -> Path:
    """Train ``algo`` on ``env_id``; returns the run folder. With ``resume`` continue the run in ``out`` from its
    latest checkpoint up to its configured number of timesteps (or ``timesteps``, which then extends it),
    appending to its logs."""
    if algo not in ALGOS:
        raise ValueError(f"algo must be one of {sorted(ALGOS)}, got {algo!r}")
    if not resume and env_id not in gym.registry:
        ours = sorted(name for name in gym.registry if name.startswith("biped_envs/"))
        raise ValueError(f"unknown env {env_id!r}; biped_envs registers {ours}")
    out = Path(out) if out is not None else Path("runs") / f"{env_id.split('/')[-1]}_{algo}_seed{seed}"
    torch.set_num_threads(1)  # small MLPs: threads only contend with the envs on 2 cores
    config_path = out / "config.yml"
    if resume:
        if not config_path.exists():
            raise ValueError(f"--resume needs a run folder with config.yml; {out} has none")
        config = yaml.safe_load(config_path.read_text())
        env_id, algo, seed = config["env_id"], config["algo"], config["seed"]
        env_kwargs, hyperparams, n_envs, vec = config["env_kwargs"], config["hyperparams"], config["n_envs"], \
            config["vec"]
        total = int(float(timesteps)) if timesteps is not None else config["timesteps"]
        if total != config["timesteps"]:  # a resume may extend the run
            config["timesteps"] = total
            config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    else:
        hyperparams = hyperparams or hyperparams_for(env_id, algo)
        env_kwargs = dict(env_kwargs or {})
        n_envs = int(n_envs) if n_envs is not None else int(hyperparams.get("n_envs", 1))
        total = int(float(timesteps if timesteps is not None else hyperparams["n_timesteps"]))
        _check_run_size(total, n_envs)
        out.mkdir(parents=True, exist_ok=True)
        config = {"env_id": env_id, "algo": algo, "seed": seed, "env_kwargs": env_kwargs, "n_envs": n_envs,
                  "timesteps": total, "vec": vec, "hyperparams": hyperparams,
                  "versions": {"biped_envs": biped_envs.__version__, "stable_baselines3": stable_baselines3.__version__,
                               "torch": str(torch.__version__), "gymnasium": gym.__version__,
                               "python": platform.python_version()}}
        config_path.write_text(yaml.safe_dump(config, sort_keys=False))
    _check_run_size(total, n_envs)
    run, algo_kwargs = split(hyperparams)
    wrapper = residual.env_wrapper(run)
    venv = build_vec_env(env_id, n_envs, seed, env_kwargs, out / "monitor", vec, append_monitor=resume,
                         wrapper=wrapper)
    eval_env = build_vec_env(env_id, 1, seed + 10_000, env_kwargs, None, "dummy", wrapper=wrapper)
    if vec == "batched":  # EvalCallback syncs VecNormalize through wrappers of the same depth as the training env's
        eval_env = VecMonitor(eval_env)
    checkpoints = out / "checkpoints"
    if resume and (checkpoints / "latest.json").exists():
        latest = json.loads((checkpoints / "latest.json").read_text())
        if run.get("normalize"):
            venv = VecNormalize.load(str(checkpoints / latest["vecnormalize"]), venv)
        model = ALGOS[algo].load(checkpoints / latest["model"], env=venv, tensorboard_log=str(out / "tb"),
                                 verbose=verbose)
    else:
        if run.get("normalize"):
            venv = VecNormalize(venv, gamma=algo_kwargs.get("gamma", 0.99))
        model = ALGOS[algo](run.get("policy", "MlpPolicy"), venv, seed=seed, tensorboard_log=str(out / "tb"),
                            verbose=verbose, **algo_kwargs)
        # The rule-based learners' starting points: the rule itself (residual), or its clone (warm start).
        if "residual" in run:
            residual.start_at_rule(model)
        if "warm_start" in run:  # the clone, before PPO, is kept beside the run: bc_ppo:<run>/cloned_model.zip
            warm_start.pretrain(model, venv, env_id, env_kwargs, run["warm_start"], seed, out)
            save_policy(model, venv, out / "cloned_model.zip", out / "cloned_vecnormalize.pkl")
    if run.get("normalize"):
        eval_env = VecNormalize(eval_env, training=False, norm_reward=False)
    checkpoint = AtomicCheckpointCallback(checkpoint_freq, checkpoints)
    evaluation = EvalCallback(eval_env, n_eval_episodes=eval_episodes, eval_freq=max(1, eval_freq // n_envs),
                              best_model_save_path=str(out), log_path=str(out / "eval"), deterministic=True,
                              callback_on_new_best=SaveStatsOnBest(out / "best_vecnormalize.pkl"), verbose=0)
    wall_clock = WallClockCallback(min(eval_freq, checkpoint_freq), out / "wallclock.csv")
    remaining = total - model.num_timesteps
    if remaining > 0:
        model.learn(remaining, callback=CallbackList([checkpoint, evaluation, wall_clock]),
                    progress_bar=progress_bar, reset_num_timesteps=not resume, tb_log_name=algo.upper())
    checkpoint.save()
    save_policy(model, model.get_env(), out / "model.zip", out / "vecnormalize.pkl")
    venv.close()
    eval_env.close()
    return out

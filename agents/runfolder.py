"""The files of a run folder, written atomically and read back without executing anything from them.

Trust: a run folder (ours in ``trained_agents/`` included) is data, never code. ``config.yml`` is read with
``yaml.safe_load`` and validated (a registered ``biped_envs/`` env ID, a known algorithm, known hyperparameter
names); the model is rebuilt from that config and only its weights are read from the zip, through
``torch.load(weights_only=True)`` (SB3's ``set_parameters`` path); the zip's ``data`` entry is read as plain JSON,
never through SB3's ``json_to_data`` (which unpickles its ``:serialized:`` entries); VecNormalize statistics are
plain arrays in an ``.npz`` read with ``allow_pickle=False``; checkpoints are found by their names inside
``checkpoints/``, so no path read from a file can point outside the folder.

Every file is written to ``<name>.tmp`` beside it, flushed to disk and renamed over the old one: a kill or a full
disk leaves the previous version intact. The Monitor CSVs and TensorBoard event files are append-only logs; a
resume cuts them back to the checkpoint (a row or record half-written at the kill is dropped).
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import inspect
import io
import json
import math
import os
import re
import sys
import time
import warnings
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import gymnasium as gym
import numpy as np
import yaml
from stable_baselines3 import PPO
from stable_baselines3.common.save_util import load_from_zip_file, save_to_zip_file
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor, VecNormalize

import biped_envs  # noqa: F401  (registers the env IDs a config may name)
from agents import residual
from agents.config import RUN_KEYS

# residual_ppo and bc_ppo are PPO with a rule in the loop: their YAML's ``residual`` / ``warm_start`` entries say how.
ALGOS = {"ppo": PPO, "residual_ppo": PPO, "bc_ppo": PPO}
VEC_MODES = ("dummy", "subproc", "batched")
WEIGHTS_FORMAT = "biped_envs-weights-1"
STATS_KEYS = ("obs_mean", "obs_var", "obs_count", "ret_mean", "ret_var", "ret_count", "clip_obs", "clip_reward",
              "gamma", "epsilon", "norm_obs", "norm_reward", "timesteps")
CHECKPOINT = re.compile(r"step_(\d+)\.json")
MONITOR_FILE = re.compile(r"(\d+|batched)\.monitor\.csv")
# Files and folders a training writes (``--overwrite`` removes these and nothing else).
RUN_ENTRIES = ("config.yml", "model.zip", "vecnormalize.npz", "best_model.zip", "best_vecnormalize.npz",
               "wallclock.csv", "checkpoints", "monitor", "eval", "tb", "warm_start.json", "cloned_model.zip",
               "cloned_vecnormalize.npz")
DISK_FULL = (errno.ENOSPC, errno.EDQUOT)


class RunFolderError(ValueError):
    """A run folder that cannot be used as asked (with what to do about it)."""


def say(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


# --- atomic writes -------------------------------------------------------------------------------------------
def _write_durably(path: Path, data: bytes) -> None:
    with open(path, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())


def atomic_write_many(files: list[tuple[Path, bytes]]) -> None:
    """Each ``(path, data)`` to ``path.tmp`` (flushed to disk), then all renamed over the old files: a full disk or
    any other error while writing leaves every old file as it was (and no tmp file). A kill between two renames can
    still part files that belong together, so such files carry a step count that their loader compares."""
    temporaries = [(path.with_name(path.name + ".tmp"), path, data) for path, data in files]
    try:
        for tmp, _, data in temporaries:
            _write_durably(tmp, data)
    except BaseException:
        for tmp, _, _ in temporaries:
            with contextlib.suppress(FileNotFoundError):
                tmp.unlink()
        raise
    for tmp, path, _ in temporaries:
        os.replace(tmp, path)


def atomic_write(path: Path, data: bytes) -> None:
    atomic_write_many([(path, data)])


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write(path, text.encode())


def inside(folder: Path, pattern: str) -> list[Path]:
    """The files under ``folder`` matching ``pattern`` that really lie inside it (not through a symlink)."""
    root = folder.resolve()
    return sorted(path for path in folder.rglob(pattern)
                  if path.is_file() and not path.is_symlink() and path.resolve().is_relative_to(root))


def remove_temporaries(folder: Path) -> list[Path]:
    """Delete the ``*.tmp`` files a killed write left in the run folder; returns them."""
    found = inside(folder, "*.tmp")
    for path in found:
        path.unlink()
    return found


def is_disk_full(error: BaseException) -> bool:
    return isinstance(error, OSError) and error.errno in DISK_FULL


# --- the lock ------------------------------------------------------------------------------------------------
@contextlib.contextmanager
def locked(folder: Path):
    """Hold an exclusive ``flock`` on ``folder/.lock`` for the block; a second holder gets a RunFolderError."""
    folder.mkdir(parents=True, exist_ok=True)
    handle = open(folder / ".lock", "a+")
    try:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            owner = handle.read().strip() or "unknown"
            raise RunFolderError(f"run folder {folder} is in use by another training (process {owner} holds "
                                 f"{folder / '.lock'}); wait for it or choose another --out") from None
        handle.seek(0)
        handle.truncate()
        handle.write(str(os.getpid()))
        handle.flush()
        yield
    finally:
        handle.close()  # closing releases the flock


# --- config --------------------------------------------------------------------------------------------------
def biped_env_ids() -> list[str]:
    return sorted(name for name in gym.registry if name.startswith("biped_envs/"))


def check_env_id(env_id) -> str:
    if not isinstance(env_id, str) or not env_id.startswith("biped_envs/") or env_id not in gym.registry:
        raise RunFolderError(f"unknown env {env_id!r}; biped_envs registers {biped_env_ids()}")
    return env_id


def _algo_parameters(algo: str) -> set[str]:
    return set(inspect.signature(ALGOS[algo].__init__).parameters) - {"self", "policy", "env", "_init_setup_model"}


def check_hyperparams(hyperparams, algo: str) -> dict:
    """Only RUN_KEYS and the algorithm's constructor arguments, with a policy SB3 knows by name."""
    if not isinstance(hyperparams, dict):
        raise RunFolderError(f"hyperparams must be a mapping, got {type(hyperparams).__name__}")
    unknown = sorted(set(hyperparams) - set(RUN_KEYS) - _algo_parameters(algo))
    if unknown:
        raise RunFolderError(f"unknown {algo} hyperparameters {unknown}")
    policy = hyperparams.get("policy", "MlpPolicy")
    if policy not in ALGOS[algo].policy_aliases:
        raise RunFolderError(f"policy must be one of {sorted(ALGOS[algo].policy_aliases)}, got {policy!r}")
    return hyperparams


def _positive_int(config: dict, key: str) -> int:
    value = config.get(key)
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise RunFolderError(f"config.yml: {key} must be an integer >= 1, got {value!r}")
    return value


def read_config(folder: Path) -> dict:
    """``config.yml`` of a run folder, validated (see the module docstring)."""
    path = folder / "config.yml"
    if not path.is_file():
        raise RunFolderError(f"{folder} is not a run folder: it has no config.yml")
    try:
        config = yaml.safe_load(path.read_text())
    except (yaml.YAMLError, UnicodeDecodeError) as error:
        raise RunFolderError(f"{path} is not valid YAML ({error.__class__.__name__})") from None
    if not isinstance(config, dict):
        raise RunFolderError(f"{path} must hold a mapping")
    try:
        check_env_id(config.get("env_id"))
        if config.get("algo") not in ALGOS:
            raise RunFolderError(f"algo must be one of {sorted(ALGOS)}, got {config.get('algo')!r}")
        if isinstance(config.get("seed"), bool) or not isinstance(config.get("seed"), int):
            raise RunFolderError(f"seed must be an integer, got {config.get('seed')!r}")
        _positive_int(config, "n_envs")
        _positive_int(config, "timesteps")
        if config.get("vec") not in VEC_MODES:
            raise RunFolderError(f"vec must be one of {list(VEC_MODES)}, got {config.get('vec')!r}")
        if not isinstance(config.get("env_kwargs"), dict):
            raise RunFolderError(f"env_kwargs must be a mapping, got {config.get('env_kwargs')!r}")
        check_hyperparams(config.get("hyperparams"), config["algo"])
    except RunFolderError as error:
        raise RunFolderError(f"{path}: {error}") from None
    return config


def model_env(config: dict) -> gym.Env:
    """One env as the run's model sees it: ``config``'s env, inside residual PPO's rule wrapper for a residual
    run (whose model acts on the observation and the rule's action)."""
    env = gym.make(config["env_id"], **config["env_kwargs"])
    wrapper = residual.env_wrapper(config["hyperparams"])
    return env if wrapper is None else wrapper(env)


def make_model(config: dict, env, seeded: bool = True):
    """The algorithm object that ``config`` describes, on ``env``, with fresh weights (``seeded``: seeded with the
    config's seed, which also seeds the global generators, as a training must; off for loading a policy)."""
    hyperparams = config["hyperparams"]
    algo_kwargs = {key: value for key, value in hyperparams.items() if key not in RUN_KEYS}
    try:
        with warnings.catch_warnings():  # e.g. a mini-batch that does not divide a one-env rollout when loading
            warnings.simplefilter("ignore", UserWarning)
            return ALGOS[config["algo"]](hyperparams.get("policy", "MlpPolicy"), env,
                                         seed=config["seed"] if seeded else None, device="cpu", **algo_kwargs)
    except (AssertionError, TypeError, ValueError) as error:
        raise RunFolderError(f"{config['algo']} refuses the hyperparameters: {error}") from None


# --- weights -------------------------------------------------------------------------------------------------
def weights_bytes(model) -> bytes:
    """The model's ``state_dict``s in SB3's zip layout, with a plain-JSON ``data`` entry (no pickled objects)."""
    buffer = io.BytesIO()
    data = {"format": WEIGHTS_FORMAT, "num_timesteps": int(model.num_timesteps), "_n_updates": int(model._n_updates)}
    save_to_zip_file(buffer, data=data, params=model.get_parameters())
    return buffer.getvalue()


def save_weights(model, path: Path) -> None:
    atomic_write(path, weights_bytes(model))


@dataclass
class Weights:
    params: dict
    num_timesteps: int
    n_updates: int


def read_weights(path: Path) -> Weights:
    """The ``state_dict``s (``torch.load(weights_only=True)``) and step counts of a model zip, ours or SB3's."""
    try:
        with zipfile.ZipFile(path) as archive:
            data = json.loads(archive.read("data")) if "data" in archive.namelist() else {}
        _, params, _ = load_from_zip_file(path, load_data=False, device="cpu")
    except FileNotFoundError:
        raise RunFolderError(f"{path} is missing") from None
    except Exception as error:  # a truncated zip, bad JSON, or a .pth that is not plain tensors
        raise RunFolderError(f"{path} cannot be read ({error.__class__.__name__}: {str(error)[:120]})") from None
    if not isinstance(data, dict):
        data = {}
    steps, updates = data.get("num_timesteps"), data.get("_n_updates", 0)
    if not isinstance(steps, int) or not isinstance(updates, int) or "policy" not in params:
        raise RunFolderError(f"{path} is not a model zip (no num_timesteps, _n_updates or policy weights)")
    return Weights(params, steps, updates)


def load_weights(model, weights: Weights, path: Path, with_optimizer: bool = True) -> None:
    """Set ``model``'s parameters (the policy's alone, for acting, without ``with_optimizer``); every expected
    ``state_dict`` must be there, with every tensor and matching shapes."""
    wanted = set(model._get_torch_save_params()[0]) if with_optimizer else {"policy"}
    if not wanted <= set(weights.params):
        raise RunFolderError(f"{path} lacks {sorted(wanted - set(weights.params))}")
    try:
        if with_optimizer:
            model.set_parameters({name: weights.params[name] for name in wanted}, exact_match=True)
        else:
            model.policy.load_state_dict(weights.params["policy"])
    except (RuntimeError, ValueError, KeyError) as error:
        raise RunFolderError(f"{path} does not fit the model of config.yml ({str(error)[:160]})") from None
    model.num_timesteps, model._n_updates = weights.num_timesteps, weights.n_updates


# --- VecNormalize statistics ---------------------------------------------------------------------------------
def stats_bytes(venv: VecNormalize, timesteps: int) -> bytes:
    """VecNormalize's statistics and settings as an ``.npz`` of plain arrays."""
    buffer = io.BytesIO()
    np.savez(buffer, obs_mean=venv.obs_rms.mean, obs_var=venv.obs_rms.var, obs_count=venv.obs_rms.count,
             ret_mean=venv.ret_rms.mean, ret_var=venv.ret_rms.var, ret_count=venv.ret_rms.count,
             clip_obs=venv.clip_obs, clip_reward=venv.clip_reward, gamma=venv.gamma, epsilon=venv.epsilon,
             norm_obs=venv.norm_obs, norm_reward=venv.norm_reward, timesteps=timesteps)
    return buffer.getvalue()


def save_stats(venv: VecNormalize, path: Path, timesteps: int) -> None:
    atomic_write(path, stats_bytes(venv, timesteps))


def read_stats(path: Path, obs_shape: tuple[int, ...]) -> dict:
    """The statistics as plain numbers and float arrays, checked against the observation shape."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            stats = {key: archive[key] for key in STATS_KEYS}
    except FileNotFoundError:
        raise RunFolderError(f"{path} is missing (the model was trained with VecNormalize)") from None
    except Exception as error:
        raise RunFolderError(f"{path} cannot be read ({error.__class__.__name__}: {str(error)[:120]})") from None
    arrays = {key: np.asarray(stats[key], dtype=np.float64) for key in ("obs_mean", "obs_var", "ret_mean", "ret_var")}
    scalars = {key: float(stats[key]) for key in ("obs_count", "ret_count", "clip_obs", "clip_reward", "gamma",
                                                 "epsilon")}
    if arrays["obs_mean"].shape != obs_shape or arrays["obs_var"].shape != obs_shape or not all(
            np.all(np.isfinite(a)) for a in arrays.values()) or not all(math.isfinite(v) for v in scalars.values()) \
            or np.any(arrays["obs_var"] < 0) or scalars["epsilon"] <= 0:
        raise RunFolderError(f"{path} does not hold finite statistics of observations of shape {obs_shape}")
    return {**arrays, **scalars, "norm_obs": bool(stats["norm_obs"]), "norm_reward": bool(stats["norm_reward"]),
            "timesteps": int(stats["timesteps"])}


def normalized(venv: VecEnv, stats: dict, training: bool) -> VecNormalize:
    """``venv`` under a VecNormalize holding ``stats``."""
    wrapped = VecNormalize(venv, training=training, norm_obs=stats["norm_obs"], norm_reward=stats["norm_reward"],
                           clip_obs=stats["clip_obs"], clip_reward=stats["clip_reward"], gamma=stats["gamma"],
                           epsilon=stats["epsilon"])
    wrapped.obs_rms.mean, wrapped.obs_rms.var, wrapped.obs_rms.count = stats["obs_mean"], stats["obs_var"], \
        stats["obs_count"]
    wrapped.ret_rms.mean, wrapped.ret_rms.var, wrapped.ret_rms.count = stats["ret_mean"], stats["ret_var"], \
        stats["ret_count"]
    return wrapped


def stats_path_for(model_path: Path) -> Path:
    """``model.zip`` → ``vecnormalize.npz``, ``best_model.zip`` → ``best_vecnormalize.npz``,
    ``step_N.zip`` → ``step_N_vecnormalize.npz``."""
    stem = model_path.stem
    return model_path.with_name(stem.replace("model", "vecnormalize") + ".npz" if "model" in stem
                                else stem + "_vecnormalize.npz")


def save_policy(model, model_path: Path) -> None:
    """Weights and statistics (if any), together (``atomic_write_many``)."""
    files = [(model_path, weights_bytes(model))]
    env = model.get_env()
    if isinstance(env, VecNormalize):
        files.insert(0, (stats_path_for(model_path), stats_bytes(env, model.num_timesteps)))
    atomic_write_many(files)


# --- checkpoints ---------------------------------------------------------------------------------------------
@dataclass
class Progress:
    """What a checkpoint records beside the weights: everything the logs held at that step."""

    timesteps: int = 0
    seconds: float = 0.0  # training wall time
    monitor_clocks: dict[str, float] = field(default_factory=dict)  # Monitor file → its clock (s) at the step
    evaluations: dict[str, list] = field(default_factory=lambda: {"timesteps": [], "results": [], "ep_lengths": [],
                                                                  "successes": []})
    wallclock: list[list[float]] = field(default_factory=list)  # (timesteps, seconds) rows

    @classmethod
    def from_json(cls, text: str) -> Progress:
        raw = json.loads(text)
        progress = cls(timesteps=raw["timesteps"], seconds=float(raw["seconds"]),
                       monitor_clocks={str(k): float(v) for k, v in raw["monitor_clocks"].items()},
                       evaluations={key: list(raw["evaluations"][key]) for key in cls().evaluations},
                       wallclock=[[float(a), float(b)] for a, b in raw["wallclock"]])
        lengths = {len(v) for key, v in progress.evaluations.items() if key != "successes"}
        if not isinstance(progress.timesteps, int) or progress.timesteps < 0 or len(lengths) > 1 or not all(
                MONITOR_FILE.fullmatch(name) for name in progress.monitor_clocks):
            raise ValueError("inconsistent record")
        return progress

    def to_json(self) -> str:
        return json.dumps({"timesteps": self.timesteps, "seconds": self.seconds,
                           "monitor_clocks": self.monitor_clocks, "evaluations": self.evaluations,
                           "wallclock": self.wallclock})


def save_checkpoint(model, directory: Path, progress: Progress) -> None:
    """``step_N.zip`` (+ ``step_N_vecnormalize.npz``), then ``step_N.json``: the record is written last, so a
    checkpoint exists only once all of it is on disk."""
    directory.mkdir(parents=True, exist_ok=True)
    stem = f"step_{progress.timesteps}"
    save_policy(model, directory / f"{stem}.zip")
    atomic_write_text(directory / f"{stem}.json", progress.to_json())


def checkpoint_steps(directory: Path) -> list[int]:
    """The step counts of the checkpoint records in ``directory``, newest first."""
    if not directory.is_dir():
        return []
    found = (CHECKPOINT.fullmatch(path.name) for path in directory.iterdir())
    return sorted((int(match.group(1)) for match in found if match), reverse=True)


def load_newest_checkpoint(directory: Path, model, normalize: bool) -> tuple[Progress, dict | None, Weights]:
    """Load into ``model`` the newest checkpoint of which every file reads back; say which, and why newer ones
    were skipped. Returns its record, its VecNormalize statistics (None without normalisation) and weights."""
    obs_shape = model.observation_space.shape
    skipped = []
    for steps in checkpoint_steps(directory):
        stem = directory / f"step_{steps}"
        try:
            try:
                progress = Progress.from_json((directory / f"step_{steps}.json").read_text())
            except (ValueError, KeyError, TypeError, AttributeError) as error:
                raise RunFolderError(f"{stem}.json is not a checkpoint record ({error.__class__.__name__})") \
                    from None
            weights = read_weights(stem.with_suffix(".zip"))
            stats = read_stats(stats_path_for(stem.with_suffix(".zip")), obs_shape) if normalize else None
            if progress.timesteps != steps or weights.num_timesteps != steps or (stats and stats["timesteps"] != steps):
                raise RunFolderError(f"{stem}: its files disagree on the step count")
            load_weights(model, weights, stem.with_suffix(".zip"))
        except RunFolderError as error:
            skipped.append(str(error))
            continue
        for reason in skipped:
            say(f"skipped a checkpoint: {reason}")
        return progress, stats, weights
    raise RunFolderError(f"no checkpoint in {directory} loads" + (": " + "; ".join(skipped) if skipped else "")
                         + "; resuming would restart from step 0 and replace model.zip, best_model.zip and the "
                           "logs: pass --overwrite to start the run again")


# --- the logs, cut back to a checkpoint ----------------------------------------------------------------------
def write_evaluations(path: Path, evaluations: dict) -> None:
    """EvalCallback's ``evaluations.npz`` (``successes`` only when the env reports them)."""
    arrays = {"timesteps": np.asarray(evaluations["timesteps"], dtype=np.int64),
              "results": np.asarray(evaluations["results"], dtype=np.float64),
              "ep_lengths": np.asarray(evaluations["ep_lengths"], dtype=np.int64)}
    if evaluations["successes"]:
        arrays["successes"] = np.asarray(evaluations["successes"], dtype=bool)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, buffer.getvalue())


def write_wallclock(path: Path, rows: list[list[float]]) -> None:
    atomic_write_text(path, "timesteps,seconds\n" + "".join(f"{int(s)},{t:.3f}\n" for s, t in rows))


def cut_monitor_log(path: Path, clock: float) -> int:
    """Keep the Monitor CSV's header and the complete rows logged up to ``clock`` (its ``t`` column); returns how
    many rows were dropped."""
    if not path.exists():
        return 0
    lines = path.read_text(errors="replace").split("\n")
    header, rest = lines[:2], lines[2:]
    if len(header) < 2 or not header[0].startswith("#"):
        atomic_write_text(path, "")
        return len(rest)
    columns = header[1].split(",")
    kept = []
    for line in rest:
        cells = line.split(",")
        try:
            complete = len(cells) == len(columns) and float(cells[columns.index("t")]) <= clock
        except ValueError:
            complete = False
        if complete:
            kept.append(line)
    atomic_write_text(path, "\n".join(header + kept) + "\n")
    return len([line for line in rest if line]) - len(kept)


def cut_tensorboard(folder: Path, max_step: int) -> None:
    """Rewrite every event file under ``folder`` without the summaries logged after ``max_step`` (and without a
    record cut off by a kill)."""
    from tensorboard.backend.event_processing.event_file_loader import RawEventFileLoader
    from tensorboard.compat.proto import event_pb2
    from tensorboard.summary.writer.record_writer import RecordWriter

    for path in inside(folder, "events.out.tfevents.*"):
        buffer = io.BytesIO()
        writer = RecordWriter(buffer)
        for record in RawEventFileLoader(str(path)).Load():
            event = event_pb2.Event.FromString(record)
            if not event.HasField("summary") or event.step <= max_step:
                writer.write(record)
        atomic_write(path, buffer.getvalue())


def monitors(venv: VecEnv) -> list[tuple[str, Callable[[], float], Callable[[float], None]]]:
    """(file name, read its clock, set its clock) for each Monitor writing a CSV under the training ``venv``: one
    VecMonitor (``batched.monitor.csv``) or one Monitor per env (``<index>.monitor.csv``, make_vec_env's names)."""
    layer = venv
    while isinstance(layer, VecEnvWrapper):
        if isinstance(layer, VecMonitor):
            monitor = layer
            return [("batched.monitor.csv", lambda: time.time() - monitor.t_start,
                     lambda clock: setattr(monitor, "t_start", time.time() - clock))]
        layer = layer.venv

    def read(index: int) -> float:
        return time.time() - layer.get_attr("t_start", indices=[index])[0]

    def write(index: int, clock: float) -> None:
        layer.set_attr("t_start", time.time() - clock, indices=[index])

    return [(f"{i}.monitor.csv", lambda i=i: read(i), lambda clock, i=i: write(i, clock))
            for i in range(layer.num_envs)]

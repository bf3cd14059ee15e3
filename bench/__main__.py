"""Throughput of the analytic walkers, single and batched, against Walker2d-v5 and the MuJoCo walkers, PPO wall
time to the rule controller's success on CompassGaitWalk with the batched env against ``SubprocVecEnv``, and the
MuJoCo walkers' section of ``bench.mujoco`` (single env against Walker2d-v5, PPO training through the batched env).

    python -m bench                 # everything (about 8 minutes), writes docs/benchmarks.md
    python -m bench --quick         # throughput only
    python -m bench --out PATH      # write the report elsewhere

Throughput: every env is stepped with the same kind of actions its users give it (uniform random actions; ×0.3 of
full torque for the compass gait, which falls at once under full random torques and would measure resets only),
resetting as training does. Each measurement is a window of ``--window`` seconds; the windows of all envs are
interleaved ``--repeats`` times and each env keeps its best, since other work on a shared machine only ever slows a
window down. Rates are env-steps per second of wall time and per second of this process's CPU time (all threads):
on an idle machine the wall rate of a single-threaded env equals its CPU rate, and the batched env's wall rate is
its CPU rate times the cores its kernel gets.

PPO: the same evaluation for every run (32 episodes of the batched env from fixed seeds, deterministic policy, the
training run's observation normalisation) every ``eval_every`` steps, and training stops when its success rate
reaches the rule controller's (``rule_baselines.make("virtual_gravity", env)``) on that evaluation. The clock counts
``learn`` only, not the evaluations; runs that do not get there within their budget are reported as such.
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np
import torch

import biped_envs
from bench import mujoco as bench_mujoco
from biped_envs.vector import CompassGaitVectorEnv

WALK = "biped_envs/CompassGaitWalk-v0"
PASSIVE = "biped_envs/CompassGaitPassive-v0"
REFERENCE = "Walker2d-v5"
MUJOCO_IDS = ["biped_envs/CompassWalkerWalk-v0", "biped_envs/FootedWalkerWalk-v0", "biped_envs/KneeWalkerWalk-v0",
              "biped_envs/TorsoWalkerWalk-v0"]
NUM_ENVS = [1, 64, 1024, 4096, 16384]
ACTION_SCALE = 0.3  # of full torque, for the compass gait (module docstring)
TARGET_NUM_ENVS = 4096
MUJOCO_ENV_STEPS, MUJOCO_PPO_STEPS = 3000, 8192  # per run of bench.mujoco's section


# --- throughput -------------------------------------------------------------------------------------------------
@dataclass
class Rate:
    label: str
    wall: float = 0.0  # env-steps per wall second (best window)
    cpu: float = 0.0  # env-steps per CPU second of the process (best window)
    note: str = ""


class SingleEnvStepper:
    """``gym.make(env_id).step`` with random actions, resetting at episode ends."""

    def __init__(self, env_id: str, scale: float) -> None:
        self.env = gym.make(env_id)
        self.env.reset(seed=0)
        self.env.action_space.seed(0)
        self.actions = [scale * self.env.action_space.sample() for _ in range(4096)]
        self.num_envs = 1
        self._t = 0

    def step(self) -> None:
        _, _, terminated, truncated, _ = self.env.step(self.actions[self._t % len(self.actions)])
        self._t += 1
        if terminated or truncated:
            self.env.reset()


class VectorEnvStepper:
    """``gym.make_vec(env_id, num_envs).step`` with random actions (autoreset is the env's)."""

    def __init__(self, env_id: str, num_envs: int, scale: float) -> None:
        self.env = gym.make_vec(env_id, num_envs=num_envs)
        self.env.reset(seed=0)
        rng = np.random.default_rng(0)
        self.actions = [rng.uniform(-scale, scale, (num_envs, 3)).astype(np.float32) for _ in range(8)]
        self.num_envs = num_envs
        self._t = 0

    def step(self) -> None:
        self.env.step(self.actions[self._t % len(self.actions)])
        self._t += 1


def measure_window(stepper, seconds: float) -> tuple[float, float]:
    """(wall rate, CPU rate) in env-steps/s over one window of about ``seconds``."""
    steps = 0
    wall0, cpu0 = time.perf_counter(), time.process_time()
    while True:
        for _ in range(max(1, 2048 // stepper.num_envs)):
            stepper.step()
        steps += max(1, 2048 // stepper.num_envs)
        wall = time.perf_counter() - wall0
        if wall >= seconds:
            break
    cpu = time.process_time() - cpu0
    return steps * stepper.num_envs / wall, steps * stepper.num_envs / max(cpu, 1e-9)


def throughput(window: float, repeats: int, load: list[float]) -> list[Rate]:
    rows: list[tuple[Rate, object]] = []
    rows.append((Rate(f"`{REFERENCE}` `gym.make` (MuJoCo, Gymnasium)"), SingleEnvStepper(REFERENCE, 1.0)))
    for env_id in MUJOCO_IDS:
        if env_id in gym.registry:
            rows.append((Rate(f"`{env_id}` `gym.make` (MuJoCo)"), SingleEnvStepper(env_id, 1.0)))
        else:
            rows.append((Rate(f"`{env_id}` `gym.make` (MuJoCo)", note="not yet registered"), None))
    rows.append((Rate(f"`{WALK}` `gym.make`"), SingleEnvStepper(WALK, ACTION_SCALE)))
    for n in NUM_ENVS:
        rows.append((Rate(f"`{WALK}` `make_vec`, num_envs={n}"), VectorEnvStepper(WALK, n, ACTION_SCALE)))
    rows.append((Rate(f"`{PASSIVE}` `make_vec`, num_envs={TARGET_NUM_ENVS}, zero torque (every walker walking)"),
                 VectorEnvStepper(PASSIVE, TARGET_NUM_ENVS, 0.0)))
    for _, stepper in rows:  # warm-up: first compilations, caches, allocations
        if stepper is not None:
            measure_window(stepper, 0.2)
    for repeat in range(repeats):  # interleaved, so that a busy spell slows every env alike
        for rate, stepper in rows:
            if stepper is None:
                continue
            load.append(os.getloadavg()[0])
            wall, cpu = measure_window(stepper, window)
            rate.wall, rate.cpu = max(rate.wall, wall), max(rate.cpu, cpu)
        print(f"  throughput pass {repeat + 1}/{repeats} done", flush=True)
    return [rate for rate, _ in rows]


# --- PPO --------------------------------------------------------------------------------------------------------
@dataclass
class PPOConfig:
    label: str
    vec_env: str  # "batched" or "subproc"
    n_envs: int
    n_steps: int
    batch_size: int
    n_epochs: int
    budget: float  # seconds of training per run


@dataclass
class PPORun:
    config: PPOConfig
    seed: int
    wall: float = float("nan")  # training seconds until the target (or the budget)
    timesteps: int = 0
    success: float = 0.0
    reached: bool = False
    history: list = field(default_factory=list)


class Evaluator:
    """Success rate of a policy over fixed episodes of the batched env (deterministic actions)."""

    def __init__(self, env_id: str, episodes: int = 32, seed: int = 10_000) -> None:
        self.env = gym.make_vec(env_id, num_envs=episodes)
        self.seed = seed

    def success_rate(self, act) -> float:
        obs, _ = self.env.reset(seed=self.seed)
        n = self.env.num_envs
        done, success = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool)
        while not done.all():
            obs, _, terminated, truncated, infos = self.env.step(act(obs))
            ended = (terminated | truncated) & ~done
            if ended.any():
                success[ended] = infos["final_info"]["is_success"][ended]
                done |= ended
        return float(success.mean())


def rule_success(evaluator: Evaluator) -> tuple[float, str]:
    try:
        import rule_baselines
        policy = rule_baselines.make("virtual_gravity", evaluator.env)
    except Exception as error:  # noqa: BLE001 - any failure means: fall back to the fixed target
        return 0.8, f"fixed target 0.8 (rule controller unavailable: {error})"
    rate = evaluator.success_rate(lambda obs: policy.predict(obs, deterministic=True)[0])
    return rate, f"the rule controller `virtual_gravity`'s success on the same evaluation: {rate:.2f}"


def train_until(run: PPORun, target: float, evaluator: Evaluator, eval_every: int) -> PPORun:
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv, VecNormalize

    from agents.vec_env import SB3VecEnvAdapter

    config, seed = run.config, run.seed
    if config.vec_env == "batched":
        venv = SB3VecEnvAdapter(gym.make_vec(WALK, num_envs=config.n_envs))
    else:
        # "module:id" makes each worker process import biped_envs (which registers the envs) before gym.make.
        venv = make_vec_env(f"biped_envs:{WALK}", n_envs=config.n_envs, seed=seed, vec_env_cls=SubprocVecEnv)
    venv.seed(seed)
    venv = VecNormalize(venv, gamma=0.99)

    class UntilTarget(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.eval_seconds, self.last_eval = 0.0, 0

        def _on_training_start(self) -> None:
            self.start = time.perf_counter()

        def _on_step(self) -> bool:
            if self.num_timesteps - self.last_eval < eval_every:
                return True
            self.last_eval = self.num_timesteps
            t = time.perf_counter()
            rate = evaluator.success_rate(
                lambda obs: self.model.predict(venv.normalize_obs(obs), deterministic=True)[0])
            self.eval_seconds += time.perf_counter() - t
            run.wall = time.perf_counter() - self.start - self.eval_seconds
            run.timesteps, run.success = self.num_timesteps, rate
            run.history.append((self.num_timesteps, round(run.wall, 1), rate))
            run.reached = rate >= target
            return not run.reached and run.wall < config.budget

    # The RL Zoo entry of agents/hyperparams/ppo.yml for CompassGaitWalk, with the batch shape of the run.
    model = PPO("MlpPolicy", venv, n_steps=config.n_steps, batch_size=config.batch_size, n_epochs=config.n_epochs,
                learning_rate=3e-4, gamma=0.99, gae_lambda=0.95, clip_range=0.2, seed=seed, device="cpu",
                policy_kwargs={"net_arch": [64, 64], "log_std_init": -1.0})
    model.learn(100_000_000, callback=UntilTarget())
    venv.close()
    return run


PPO_CONFIGS = [
    PPOConfig("`SubprocVecEnv`, 8 × `gym.make` (the RL Zoo config)", "subproc", 8, 256, 256, 10, budget=240.0),
    PPOConfig("batched, 8 envs (the same config)", "batched", 8, 256, 256, 10, budget=180.0),
    PPOConfig("batched, 64 envs, n_steps 64, batch 1024", "batched", 64, 64, 1024, 10, budget=90.0),
]


def ppo_comparison(seeds: list[int], load: list[float]) -> tuple[list[list[PPORun]], str]:
    # torch's OpenMP pool, when a core is taken by other work, stalls each small op: one thread is ~6x faster here.
    torch.set_num_threads(1)
    evaluator = Evaluator(WALK)
    target, target_note = rule_success(evaluator)
    results = []
    for config in PPO_CONFIGS:
        runs = []
        for seed in seeds:
            load.append(os.getloadavg()[0])
            run = train_until(PPORun(config, seed), target, evaluator, eval_every=16_384)
            print(f"  PPO {config.label}, seed {seed}: {run.wall:.1f} s, {run.timesteps} steps, success "
                  f"{run.success:.2f}", flush=True)
            runs.append(run)
        results.append(runs)
    load.append(os.getloadavg()[0])
    return results, target_note


# --- report -----------------------------------------------------------------------------------------------------
def machine() -> dict[str, str]:
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        model = next((line.split(":", 1)[1].strip() for line in lscpu.splitlines() if line.startswith("Model name")),
                     platform.processor())
    except OSError:
        model = platform.processor()
    try:
        cores = subprocess.run(["nproc"], capture_output=True, text=True, check=False).stdout.strip()
    except OSError:
        cores = str(os.cpu_count())
    return {
        "cpu": model, "nproc": cores, "batch threads": str(numba.config.NUMBA_NUM_THREADS),
        "python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
        "gymnasium": gym.__version__, "torch": torch.__version__, "biped_envs": biped_envs.__version__,
    }


def _fmt(rate: float) -> str:
    return f"{rate:,.0f}" if rate > 0 else "–"


def report(rates: list[Rate], results: list[list[PPORun]] | None, target_note: str, info: dict[str, str],
           load: list[float], command: str, started: str, seconds: float) -> str:
    reference = next(rate for rate in rates if rate.label.startswith(f"`{REFERENCE}`"))
    single = next(rate for rate in rates if rate.label == f"`{WALK}` `gym.make`")
    lines = [
        "# Benchmarks",
        "",
        f"Generated by `{command}` on {started} in {seconds / 60:.1f} min. Machine: **{info['cpu']}**, "
        f"`nproc` = {info['nproc']} (batched-kernel threads {info['batch threads']}); Python {info['python']}, numpy "
        f"{info['numpy']}, numba {info['numba']}, Gymnasium {info['gymnasium']}, torch {info['torch']}.",
        "",
        f"The machine is shared with other engineers' jobs: the 1-minute load average during the run was "
        f"{min(load):.2f}–{max(load):.2f} (on {info['nproc']} cores), so the wall rates are lower bounds of what "
        "an idle machine gives; the CPU rates are not inflated by waiting for a core. Method: `bench/__main__.py`.",
        "",
        "## Throughput (env-steps per second)",
        "",
        f"| env | wall steps/s | CPU steps/s | wall ÷ {REFERENCE} | wall ÷ single `gym.make` CompassGait |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for rate in rates:
        if rate.note:
            lines.append(f"| {rate.label} | {rate.note} | | | |")
            continue
        lines.append(f"| {rate.label} | {_fmt(rate.wall)} | {_fmt(rate.cpu)} | {rate.wall / reference.wall:,.1f}× "
                     f"| {rate.wall / single.wall:,.1f}× |")
    at_target = next(rate for rate in rates if rate.label == f"`{WALK}` `make_vec`, num_envs={TARGET_NUM_ENVS}")
    lines += [
        "",
        f"Targets (issue 6): ≥ 2,000,000 env-steps/s at num_envs {TARGET_NUM_ENVS}: **{_fmt(at_target.wall)}** "
        f"wall ({_fmt(at_target.cpu)} per CPU second); single-env `gym.make` step ≥ 30,000/s: "
        f"**{_fmt(single.wall)}** wall ({_fmt(single.cpu)} per CPU second).",
    ]
    if results is not None:
        baseline = float(np.median([run.wall for run in results[0]]))
        lines += [
            "",
            "## PPO wall time to the rule controller's success on CompassGaitWalk",
            "",
            f"Target: {target_note}. Evaluation every 16,384 steps on 32 fixed episodes; wall time counts training "
            f"only; torch on one thread for every run; seeds {[run.seed for run in results[0]]} per config (runs with "
            "the same seed do not share sample paths across configs: SubprocVecEnv returns float64 rewards where the "
            "others return float32, and the batch shapes differ).",
            "",
            "| run | reached | training wall, median (s) | per seed (s) | timesteps, median | training steps/s "
            "| speed-up vs SubprocVecEnv (medians) |",
            "| --- | --- | ---: | --- | ---: | ---: | ---: |",
        ]
        for runs in results:
            wall = float(np.median([run.wall for run in runs]))
            reached = sum(run.reached for run in runs)
            steps = float(np.median([run.timesteps for run in runs]))
            rate = sum(run.timesteps for run in runs) / sum(run.wall for run in runs)
            per_seed = ", ".join(f"{run.wall:.1f}" + ("" if run.reached else " (not reached)") for run in runs)
            lines.append(f"| {runs[0].config.label} | {reached}/{len(runs)} | {wall:.1f} | {per_seed} | {steps:,.0f} "
                         f"| {rate:,.0f} | {baseline / wall:.1f}× |")
        lines += ["", "Evaluation history (timesteps, training seconds, success):", ""]
        lines += [f"- {run.config.label}, seed {run.seed}: {run.history}" for runs in results for run in runs]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description="biped-envs benchmarks (issue 6)")
    parser.add_argument("--quick", action="store_true", help="throughput only, no PPO")
    parser.add_argument("--out", type=Path, default=Path("docs/benchmarks.md"), help="report path")
    parser.add_argument("--window", type=float, default=1.5, help="seconds per measurement window")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved windows per env (best is kept)")
    parser.add_argument("--seeds", type=int, default=3, help="PPO runs per config")
    args = parser.parse_args()
    command = "python -m bench " + " ".join(sys.argv[1:])
    started = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    t0 = time.perf_counter()
    load = [os.getloadavg()[0]]
    info = machine()
    print(f"machine: {info['cpu']}, nproc {info['nproc']}; load {load[0]:.2f}", flush=True)
    assert gym.spec(WALK).vector_entry_point is not None and \
        isinstance(gym.make_vec(WALK, num_envs=2).unwrapped, CompassGaitVectorEnv)
    rates = throughput(args.window, args.repeats, load)
    results, target_note = (None, "") if args.quick else ppo_comparison(list(range(args.seeds)), load)
    mujoco_section = "" if args.quick else "\n" + bench_mujoco.section(
        *bench_mujoco.measure(MUJOCO_ENV_STEPS, MUJOCO_PPO_STEPS, args.repeats), command.strip(), MUJOCO_ENV_STEPS,
        MUJOCO_PPO_STEPS)
    load.append(os.getloadavg()[0])
    text = report(rates, results, target_note, info, load, command.strip(), started, time.perf_counter() - t0)
    text += mujoco_section
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text + kept_sections(args.out))
    print(text)
    print(f"written to {args.out}")


#: Sections of the report that other commands measure (biped_envs._compile's cold start): kept as they are.
KEPT_SECTIONS = ("## Cold start",)


def kept_sections(path: Path) -> str:
    """The tail of the existing report from the first of ``KEPT_SECTIONS`` on ("" without one)."""
    old = path.read_text() if path.exists() else ""
    starts = [old.index(heading) for heading in KEPT_SECTIONS if heading in old]
    return "\n" + old[min(starts):] if starts else ""


if __name__ == "__main__":
    main()

"""Micro-benchmark of the batched compass gait: µs of CPU per env-step for the kernel alone and for the whole
``make_vec`` step, at the throughput benchmark's actions (uniform random, ×0.3 of full torque, resetting as the
env's autoreset does).

    python -m bench.micro                 # num_envs 4096
    python -m bench.micro --num-envs 1024 --repeats 7

CPU time, not wall time, is the figure to compare across runs on a shared machine: ``time.process_time`` (all
threads of the process) for the pooled kernel and the full step, ``time.thread_time`` for the serial kernel on the
calling thread. Each figure is the best of ``--repeats`` passes. The kernel is timed on states and inputs recorded
from the env itself, so it sees the same mix of phases (walking, falling, resetting) as the full step; the serial
kernel also with every walker stepped alone (``walker_step`` row by row, as before ``models.lanes``), which shows
what the side-by-side blocks gain.

Threads: the pooled figures are the pool's even where ``batch`` would choose the calling thread alone
(``batch.CHOOSE_THREADS`` off); the full step is as users get it. For the env-step kernel (``batch.step_envs``:
physics, readout, reward and info) the pooled pass is also timed on the wall clock, with the cores it used (process
CPU / wall) and the time its threads spent runnable but waiting for a core (the kernel's run-queue delay,
``/proc/self/task/*/schedstat``), at each ``--chunks`` setting of ``batch.CHUNKS_PER_THREAD``: a speed-up below the
thread count with CPU time equal to the serial loop's and a large run-queue wait means other processes held the
cores, not that the threads got in each other's way.
"""

from __future__ import annotations

import argparse
import glob
import os
import time

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs.envs.compass_gait import MAX_SUBSTEP
from biped_envs.models import batch
from numba import config

WALK = "biped_envs/CompassGaitWalk-v0"
ACTION_SCALE = 0.3


def _record(env, actions, steps: int):
    """(state before, inputs) of ``steps`` consecutive steps of ``env``."""
    states, inputs = [], []
    for t in range(steps):
        before = env.unwrapped._states.copy()
        env.step(actions[t % len(actions)])
        states.append(before)
        inputs.append(env.unwrapped._inputs.copy())
    return states, inputs


def _run_queue_wait() -> float:
    """Seconds the threads of this process have spent runnable, waiting for a core (Linux schedstat)."""
    total = 0
    for path in glob.glob("/proc/self/task/*/schedstat"):
        try:
            with open(path) as f:
                total += int(f.read().split()[1])
        except (OSError, IndexError, ValueError):  # a thread that just ended, or no schedstat
            pass
    return total * 1e-9


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=100, help="vector steps per pass")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--single", action="store_true", help="also time the single env gym.make")
    parser.add_argument("--chunks", type=int, nargs="+", default=[batch.CHUNKS_PER_THREAD],
                        help="CHUNKS_PER_THREAD settings to time the pooled env-step kernel at")
    args = parser.parse_args()
    n = args.num_envs
    env = gym.make_vec(WALK, num_envs=n)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-ACTION_SCALE, ACTION_SCALE, (n, 3)).astype(np.float32) for _ in range(8)]
    for t in range(100):  # warm-up: compilation, and a steady mix of phases
        env.step(actions[t % 8])
    venv = env.unwrapped
    p, dt = venv._p, venv.dt
    states, inputs = _record(env, actions, args.steps)
    work = np.empty_like(states[0])
    readouts = np.empty_like(venv._readouts)
    load = [os.getloadavg()[0]]

    def best(fn, clock):
        results = []
        for _ in range(args.repeats):
            c0 = clock()
            fn()
            results.append(clock() - c0)
        return min(results)

    def serial_kernel():
        for S, U in zip(states, inputs):
            np.copyto(work, S)
            batch._step_rows(work, U, p, dt, MAX_SUBSTEP)

    def one_by_one_kernel():
        for S, U in zip(states, inputs):
            np.copyto(work, S)
            batch._step_rows_one_by_one(work, U, p, dt, MAX_SUBSTEP)

    def pooled_kernel():
        for S, U in zip(states, inputs):
            np.copyto(work, S)
            batch.step_walkers(work, U, p, dt, MAX_SUBSTEP)

    def serial_readout():
        for S, U in zip(states, inputs):
            batch._read_rows(S, U, readouts, p)

    def copies():
        for S in states:
            np.copyto(work, S)

    # The env-step kernel on the same recorded states: fixed actions and no pushes (Walk has none).
    coefficients = venv.task.kernel_coefficients()
    env_actions = np.asarray(actions[0], dtype=np.float64)
    pushes, before, observations = np.zeros(n), np.empty((n, 2)), np.empty((n, batch.N_OBS))
    outputs = batch.new_outputs(n)

    def env_kernel(pooled: bool):
        def run():
            for S, U in zip(states, inputs):
                np.copyto(work, S)
                args = (work, U, readouts, observations, env_actions, pushes, venv._torque_scale, before,
                        venv._time, venv._start_x)
                if pooled:
                    batch.step_envs(*args, outputs, coefficients, p, dt, MAX_SUBSTEP)
                else:
                    batch._step_env_rows(0, n, *args, *outputs, coefficients, p, dt, MAX_SUBSTEP)
        return run

    def pooled_env_kernel_at(chunks: int) -> tuple[float, float, float]:
        """(wall, process CPU, run-queue wait) of the pooled env-step kernel, best pass by wall."""
        batch.CHUNKS_PER_THREAD = chunks
        results = []
        for _ in range(args.repeats):
            w0, c0, q0 = time.perf_counter(), time.process_time(), _run_queue_wait()
            env_kernel(True)()
            results.append((time.perf_counter() - w0, time.process_time() - c0, _run_queue_wait() - q0))
        return min(results)

    def full_step():
        for t in range(args.steps):
            env.step(actions[t % 8])

    env_steps = args.steps * n
    per = 1e6 / env_steps
    copy = best(copies, time.thread_time)
    kernel_serial = best(serial_kernel, time.thread_time) - copy
    kernel_one_by_one = best(one_by_one_kernel, time.thread_time) - copy
    batch.CHOOSE_THREADS = False  # the pool itself, whether or not it is the faster way here
    kernel_pooled = best(pooled_kernel, time.process_time) - copy
    readout = best(serial_readout, time.thread_time)
    env_serial = best(env_kernel(False), time.thread_time) - copy
    env_serial_wall = best(env_kernel(False), time.perf_counter) - copy
    default_chunks = batch.CHUNKS_PER_THREAD
    env_pooled = {chunks: pooled_env_kernel_at(chunks) for chunks in args.chunks}
    batch.CHUNKS_PER_THREAD = default_chunks
    batch.CHOOSE_THREADS = True  # the full step as users get it
    load.append(os.getloadavg()[0])
    full_cpu = best(full_step, time.process_time)
    full_wall = best(full_step, time.perf_counter)
    load.append(os.getloadavg()[0])
    print(f"num_envs {n}, {args.steps} steps x {args.repeats} repeats, load average {min(load):.2f}-{max(load):.2f}")
    print(f"  kernel, serial (thread CPU)      {kernel_serial * per:7.3f} us/env-step")
    print(f"  kernel, serial, walkers one by one (no side-by-side blocks) {kernel_one_by_one * per:7.3f} us/env-step")
    print(f"  kernel, pooled (process CPU)     {kernel_pooled * per:7.3f} us/env-step")
    print(f"  readout, serial (thread CPU)     {readout * per:7.3f} us/env-step")
    print(f"  env-step kernel, serial (thread CPU) {env_serial * per:7.3f} us/env-step  (physics, readout, outputs); "
          f"wall {env_serial_wall * per:7.3f}")
    for chunks, (wall, cpu, wait) in env_pooled.items():
        print(f"  env-step kernel, pooled, {config.NUMBA_NUM_THREADS} threads x {chunks} chunks: wall "
              f"{(wall - copy) * per:7.3f} us/env-step, process CPU {(cpu - copy) * per:7.3f}, cores used "
              f"{cpu / wall:4.2f}, run-queue wait {1e3 * wait / args.steps:6.3f} ms per vector step, speed-up "
              f"{env_serial_wall / (wall - copy):4.2f}x over the serial wall")
    print(f"  full make_vec step (process CPU) {full_cpu * per:7.3f} us/env-step")
    print(f"  full make_vec step, wall         {env_steps / full_wall:12,.0f} env-steps/s")
    if args.single:
        single = gym.make(WALK)
        single.reset(seed=0)
        single.action_space.seed(0)
        acts = [ACTION_SCALE * single.action_space.sample() for _ in range(4096)]

        def single_steps():
            for a in acts:
                _, _, terminated, truncated, _ = single.step(a)
                if terminated or truncated:
                    single.reset()

        single_steps()
        cpu = best(single_steps, time.process_time)
        print(f"  single gym.make step (CPU)       {len(acts) / cpu:12,.0f} steps/s")


if __name__ == "__main__":
    main()

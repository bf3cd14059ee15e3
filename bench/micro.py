"""Micro-benchmark of the batched compass gait: µs of CPU per env-step for the kernel alone and for the whole
``make_vec`` step, at the throughput benchmark's actions (uniform random, ×0.3 of full torque, resetting as the
env's autoreset does).

    python -m bench.micro                 # num_envs 4096
    python -m bench.micro --num-envs 1024 --repeats 7

CPU time, not wall time, is the figure to compare across runs on a shared machine: ``time.process_time`` (all
threads of the process) for the pooled kernel and the full step, ``time.thread_time`` for the serial kernel on the
calling thread. Each figure is the best of ``--repeats`` passes. The kernel is timed on states and inputs recorded
from the env itself, so it sees the same mix of phases (walking, falling, resetting) as the full step.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs.envs.compass_gait import MAX_SUBSTEP
from biped_envs.models import batch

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=100, help="vector steps per pass")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--single", action="store_true", help="also time the single env gym.make")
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

    def full_step():
        for t in range(args.steps):
            env.step(actions[t % 8])

    env_steps = args.steps * n
    per = 1e6 / env_steps
    copy = best(copies, time.thread_time)
    kernel_serial = best(serial_kernel, time.thread_time) - copy
    kernel_pooled = best(pooled_kernel, time.process_time) - copy
    readout = best(serial_readout, time.thread_time)
    load.append(os.getloadavg()[0])
    full_cpu = best(full_step, time.process_time)
    full_wall = best(full_step, time.perf_counter)
    load.append(os.getloadavg()[0])
    print(f"num_envs {n}, {args.steps} steps x {args.repeats} repeats, load average {min(load):.2f}-{max(load):.2f}")
    print(f"  kernel, serial (thread CPU)      {kernel_serial * per:7.3f} us/env-step")
    print(f"  kernel, pooled (process CPU)     {kernel_pooled * per:7.3f} us/env-step")
    print(f"  readout, serial (thread CPU)     {readout * per:7.3f} us/env-step")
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

"""Do two threads of one process get two cores' work out of the batched physics kernel? Against two processes.

    python -m bench.threads               # 4096 envs: half the rows each

On states and inputs recorded from ``make_vec(CompassGaitWalk-v0)`` at the throughput benchmark's actions (as
``bench.micro`` records them), the serial physics kernel (``batch._step_rows``) is timed on half the rows: alone,
in two processes at once (each its own half), and in two threads of one process at once (each on its own copy of
its half's states, inputs and parameters, so that no data is shared). µs of CPU per env-step, best of
``--repeats`` passes; a figure well above the one alone means the runs slowed each other.
"""

from __future__ import annotations

import argparse
import multiprocessing
import threading
import time

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
from bench.micro import ACTION_SCALE, WALK, _record
from biped_envs.envs.compass_gait import MAX_SUBSTEP
from biped_envs.models import batch


def recorded(num_envs: int, steps: int):
    """(states, inputs, params, dt) of ``steps`` consecutive steps after a 100-step warm-up."""
    env = gym.make_vec(WALK, num_envs=num_envs)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = [rng.uniform(-ACTION_SCALE, ACTION_SCALE, (num_envs, 3)).astype(np.float32) for _ in range(8)]
    for t in range(100):
        env.step(actions[t % 8])
    states, inputs = _record(env, actions, steps)
    return states, inputs, env.unwrapped._p.copy(), env.unwrapped.dt


def cpu_per_env_step(states, inputs, rows: slice, p, dt, repeats: int) -> float:
    """Best CPU time (this thread's) per env-step of the serial kernel on ``rows`` of the recorded steps."""
    mine = [(S[rows].copy(), U[rows].copy()) for S, U in zip(states, inputs)]
    work = np.empty_like(mine[0][0])
    p = p.copy()
    best = np.inf
    for _ in range(repeats):
        c0 = time.thread_time()
        for S, U in mine:
            np.copyto(work, S)
            batch._step_rows(work, U, p, dt, MAX_SUBSTEP)
        best = min(best, time.thread_time() - c0)
    return best * 1e6 / (len(mine) * work.shape[0])


def _in_process(args, queue) -> None:
    queue.put(cpu_per_env_step(*args))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--num-envs", type=int, default=4096)
    parser.add_argument("--steps", type=int, default=60, help="recorded vector steps")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if args.num_envs < 2 or args.steps < 1 or args.repeats < 1:
        parser.error("--num-envs must be at least 2, --steps and --repeats at least 1")
    states, inputs, p, dt = recorded(args.num_envs, args.steps)
    half = args.num_envs // 2
    halves = (slice(0, half), slice(half, 2 * half))
    cpu_per_env_step(states, inputs, halves[0], p, dt, 1)  # compile before anything is timed

    alone = cpu_per_env_step(states, inputs, halves[0], p, dt, args.repeats)

    context = multiprocessing.get_context("fork")
    queue = context.Queue()
    processes = [context.Process(target=_in_process, args=((states, inputs, rows, p, dt, args.repeats), queue))
                 for rows in halves]
    for process in processes:
        process.start()
    in_processes = [queue.get() for _ in processes]
    for process in processes:
        process.join()

    in_threads = [0.0, 0.0]

    def in_thread(k: int) -> None:
        in_threads[k] = cpu_per_env_step(states, inputs, halves[k], p, dt, args.repeats)

    threads = [threading.Thread(target=in_thread, args=(k,)) for k in range(2)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()

    print(f"serial physics kernel on {half} of {args.num_envs} envs, {args.steps} recorded Walk steps, "
          f"µs CPU per env-step (best of {args.repeats}):")
    print(f"  alone                            {alone:.3f}")
    print(f"  two processes at once            {in_processes[0]:.3f} / {in_processes[1]:.3f}")
    print(f"  two threads of one process       {in_threads[0]:.3f} / {in_threads[1]:.3f}")


if __name__ == "__main__":
    main()

"""Throughput of the batched compass gait alone: ``make_vec(...).step`` in env-steps per second of wall time and of
process CPU time, at the throughput benchmark's actions (``bench.__main__``: uniform random, ×0.3 of full torque,
the env's own autoreset), in a few seconds instead of the full benchmark's minutes.

    python -m bench.vector                          # num_envs 4096 and 16384
    python -m bench.vector --num-envs 4096 --repeats 5 --window 1.0

Each figure is the best of ``--repeats`` windows of ``--window`` seconds, the sizes interleaved, as in
``bench.__main__``; the 1-minute load average is printed with every line, since on a shared machine only the CPU
rate is comparable across runs (compare variants by ratios within one run, or alternate runs).
"""

from __future__ import annotations

import argparse
import os

from bench.__main__ import ACTION_SCALE, WALK, VectorEnvStepper, measure_window


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--num-envs", type=int, nargs="+", default=[4096, 16384])
    parser.add_argument("--window", type=float, default=1.0, help="seconds per measurement window")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved windows per size (best is kept)")
    parser.add_argument("--env-id", default=WALK)
    args = parser.parse_args()
    steppers = {n: VectorEnvStepper(args.env_id, n, ACTION_SCALE) for n in args.num_envs}
    for stepper in steppers.values():  # compilation, caches, a steady mix of phases
        measure_window(stepper, 0.5)
    best = {n: [0.0, 0.0] for n in args.num_envs}
    load = []
    for _ in range(args.repeats):
        for n, stepper in steppers.items():
            load.append(os.getloadavg()[0])
            wall, cpu = measure_window(stepper, args.window)
            best[n] = [max(best[n][0], wall), max(best[n][1], cpu)]
    load.append(os.getloadavg()[0])
    print(f"{args.env_id}, best of {args.repeats} x {args.window} s windows, load average "
          f"{min(load):.2f}-{max(load):.2f}")
    for n, (wall, cpu) in best.items():
        print(f"  num_envs {n:6d}: {wall:12,.0f} env-steps/s wall  {cpu:12,.0f} per CPU second  "
              f"({1e3 * n / wall:.3f} ms wall per step)")


if __name__ == "__main__":
    main()

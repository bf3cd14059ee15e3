"""The command line of biped-envs. With no arguments it runs the main demo on the embedded default.

    python train.py            # the demo: roll out the analytic walkers and print their metrics
"""

from __future__ import annotations

import argparse
import math

import gymnasium as gym
import numpy as np

import biped_envs  # noqa: F401  (registers the envs)
from biped_envs import analysis
from biped_envs.models.params import CompassGaitParams
from biped_envs.tasks import THESIS_PASSIVE_STATE

DEMO_ENVS = ["biped_envs/CompassGaitPassive-v0", "biped_envs/CompassGaitWalk-v0",
             "biped_envs/CompassGaitStart-v0", "biped_envs/CompassGaitRecover-v0"]


def rollout(env_id: str, seed: int) -> dict:
    env = gym.make(env_id)
    env.reset(seed=seed)
    total = 0.0
    while True:
        _, reward, terminated, truncated, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        total += reward
        if terminated or truncated:
            break
    env.close()
    return {"return": total, "steps": info["steps_taken"], "distance": info["distance"],
            "fall": info["fall_reason"] or "-", "success": info["is_success"]}


def demo() -> None:
    params = CompassGaitParams(slope=math.radians(3.0))
    fixed = analysis.find_fixed_point(analysis.compass_gait_stepper(params),
                                      analysis.state_to_section(np.array(THESIS_PASSIVE_STATE)))
    print("Passive compass gait on a 3° slope (thesis ch. 3.5):")
    print(f"  limit cycle (θ_st, θ̇_st, θ̇_sw) = {np.round(fixed.point, 6)}, residual {fixed.residual:.1e}")
    print(f"  step-map eigenvalue moduli {np.round(np.abs(fixed.eigenvalues), 4)} -> "
          f"{'stable' if fixed.stable else 'unstable'}")
    print("\nZero-torque rollouts (seed 0) of every analytic env:")
    print(f"  {'env':38s} {'return':>8s} {'steps':>6s} {'distance':>9s} {'fall':>10s} {'success':>8s}")
    for env_id in DEMO_ENVS:
        r = rollout(env_id, seed=0)
        print(f"  {env_id:38s} {r['return']:8.1f} {r['steps']:6d} {r['distance']:9.2f} {r['fall']:>10s} "
              f"{str(r['success']):>8s}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.parse_args()
    demo()


if __name__ == "__main__":
    main()

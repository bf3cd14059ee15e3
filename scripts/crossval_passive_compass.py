"""Cross-validate the MuJoCo compass twin against the analytic compass gait, walking passively down a slope.

    python scripts/crossval_passive_compass.py [--steps 20] [--slope-deg 3] [--plot runs/crossval_passive_compass.png]

The comparison itself is ``biped_envs.reproduce.mujoco_twin`` (its docstring says what is compared and how).
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from biped_envs.reproduce.mujoco_twin import (  # noqa: F401  (the names tests/test_mujoco_models.py uses)
    analytic_passive_gait,
    analytic_passive_walk,
    comparison_table,
    mujoco_passive_walk,
    plot_leg_angles,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20, help="heel strikes to compare")
    parser.add_argument("--slope-deg", type=float, default=3.0)
    parser.add_argument("--plot", type=Path, default=Path("runs/crossval_passive_compass.png"))
    args = parser.parse_args()
    slope = math.radians(args.slope_deg)
    gait = analytic_passive_gait(slope)
    print(f"analytic limit cycle on {args.slope_deg:g}°: (θ_st, θ_sw, θ̇_st, θ̇_sw) = "
          f"({', '.join(f'{v:.4f}' for v in gait.state)})")
    mujoco = mujoco_passive_walk(gait.state, slope, args.steps)
    print(comparison_table(gait, mujoco))
    plot_leg_angles(analytic_passive_walk(gait, args.steps), mujoco, args.plot)
    print(f"leg angles plotted in {args.plot}")


if __name__ == "__main__":
    main()

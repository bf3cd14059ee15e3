"""Cross-validate the four-bar push-off (thesis ch. 6.5): analytic model against MuJoCo, for any case.

    python scripts/crossval_four_bar.py [--half-angle 0.2] [--torque-factor 1.2] [--plot docs/crossval_four_bar.png]

The comparison itself is ``biped_envs.reproduce.four_bar`` (its docstring says what is compared and how).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from biped_envs.reproduce.four_bar import (  # noqa: F401  (the names tests/test_crossval_four_bar.py uses)
    END_MARGIN,
    SAMPLE_DT,
    comparison_table,
    onset_torque,
    plot_comparison,
    run,
    slip_condition,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--half-angle", type=float, default=0.2, help="rad, each leg from the normal at rest")
    parser.add_argument("--torque-factor", type=float, default=1.2, help="rear-ankle torque / onset torque")
    parser.add_argument("--plot", type=Path, default=Path("docs/crossval_four_bar.png"))
    args = parser.parse_args()
    params, torque, analytic, mujoco_record, comparison = run(args.half_angle, args.torque_factor)
    print(f"half-angle {args.half_angle} rad, rear-ankle torque {torque:.2f} N·m "
          f"({args.torque_factor} × onset {onset_torque(params, args.half_angle):.2f} N·m)")
    print(comparison_table(analytic, mujoco_record, comparison))
    plot_comparison(analytic, mujoco_record, params.friction, args.plot,
                    f"Four-bar push-off from rest (half-angle {args.half_angle} rad, rear ankle "
                    f"{torque:.1f} N·m): analytic vs MuJoCo footed walker")
    print(f"plotted in {args.plot}")


if __name__ == "__main__":
    main()

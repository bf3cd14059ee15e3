"""The command line of biped-envs: train PPO on a biped_envs env, or (with no arguments) run the main demo.

    python train.py                                            # demo: short PPO training, then rules vs PPO
    python train.py --env biped_envs/CompassGaitWalk-v0 --algo ppo --timesteps 1e6 --seed 0
    python train.py --env biped_envs/CompassGaitRecover-v0 --env-kwargs '{"push_force_range": [40, 40]}'
    python train.py --out runs/my_run --resume                 # continue an interrupted run
    python train.py sweep sweeps/results.yml [--backend local|ray] [--address ADDR] [--max-concurrent N]

Hyperparameters come from agents/hyperparams/<algo>.yml; runs go to runs/<env>_<algo>_seed<seed>/ under the
current directory unless --out (the demo to runs/demo/). An existing run folder is refused unless --resume or
--overwrite; one training at a time holds a folder.
Evaluate and compare with ``python -m agents.evaluate`` (see its --help); sweeps: ``python train.py sweep --help``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

# agents.* are imported in the functions: the sweep's spawned workers import this module as their __main__, and
# must set their thread counts before torch and numba load.

DEMO_ENV = "biped_envs/CompassGaitWalk-v1"
DEMO_TIMESTEPS = 100_000
DEMO_OUT = Path("runs/demo")


def demo() -> None:
    """The embedded default: train PPO briefly on level-ground walking, then compare it with the thesis' rules."""
    from agents.evaluate import evaluate
    from agents.train import train

    started = time.time()
    print(f"Training PPO on {DEMO_ENV} for {DEMO_TIMESTEPS} timesteps (a short demo; see docs/results/ for "
          "the full experiment)...")
    run = train(DEMO_ENV, timesteps=DEMO_TIMESTEPS, seed=0, out=DEMO_OUT / "ppo_seed0", eval_freq=20_000,
                eval_episodes=5, checkpoint_freq=20_000, progress_bar=True, overwrite=True)
    print(f"trained in {time.time() - started:.0f} s; comparing with the rules on the same seeds...")
    report = evaluate(DEMO_ENV, ["rule:thesis", "rule:virtual_gravity", f"ppo:{run}"], episodes=10,
                      out=DEMO_OUT / "eval", video=True)
    table = [line for line in (report / "report.md").read_text().splitlines() if line.startswith("|")]
    print("\n".join(table[:5]))
    print(f"\nreport, plots and videos in {report}/ ({time.time() - started:.0f} s in all)")


def main() -> None:
    if sys.argv[1:2] == ["sweep"]:
        from agents.sweep import main as sweep

        sweep(sys.argv[2:])
        return
    from agents.train import train

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--env", help="env ID (omit every argument for the demo)")
    parser.add_argument("--algo", default="ppo", help="ppo, residual_ppo (rule + learned correction) or bc_ppo "
                        "(PPO warm-started by cloning the rule)")
    parser.add_argument("--timesteps", type=float, default=None, help="default: the YAML's n_timesteps")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--env-kwargs", type=json.loads, default={}, help="JSON dict passed to gym.make")
    parser.add_argument("--n-envs", type=int, default=None, help="default: the YAML's n_envs")
    parser.add_argument("--vec", default="dummy", help="dummy, subproc or batched (native analytic batch)")
    parser.add_argument("--out", type=Path, default=None, help="run folder")
    parser.add_argument("--resume", action="store_true", help="continue the run in --out from its checkpoint")
    parser.add_argument("--overwrite", action="store_true", help="replace the run already in --out")
    parser.add_argument("--checkpoint-freq", type=int, default=50_000, help="timesteps between checkpoints")
    parser.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    parser.add_argument("--stop-at-plateau", type=json.loads, default=None, metavar="JSON",
                        help='stop before --timesteps once evaluation success levels off, e.g. \'{"patience": 10, '
                        '"min_timesteps": 200000}\' ({} for the defaults; agents/plateau.py states the criterion)')
    args = parser.parse_args()
    if args.env is None and not args.resume:
        demo()
        return
    if args.resume and args.out is None:
        parser.error("--resume needs --out (the run folder)")
    try:
        run = train(args.env or "", args.algo, args.timesteps, args.seed, args.env_kwargs, args.n_envs, args.out,
                    resume=args.resume, progress_bar=not args.no_progress, vec=args.vec,
                    checkpoint_freq=args.checkpoint_freq, overwrite=args.overwrite, plateau=args.stop_at_plateau)
    except ValueError as error:  # bad arguments, a run folder in use, complete or corrupt, a full disk
        print(f"error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    print(f"run folder: {run}")


if __name__ == "__main__":
    main()

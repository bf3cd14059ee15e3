"""Convert run folders of the old, pickled format to the format that loads without executing code.

Old: ``model.zip`` as ``PPO.save`` writes it (its ``data`` entry holds cloudpickled objects) and
``vecnormalize.pkl`` (a pickled VecNormalize). New: ``model.zip`` with the same weights and a plain-JSON ``data``,
and ``vecnormalize.npz`` (the statistics as arrays); see ``agents.runfolder``. The same for ``best_model.zip`` and
``checkpoints/step_N.zip`` with their statistics. The old files are unpickled here, so convert only folders you
trust (ours in trained_agents/ were made by agents.experiment). The pickles are deleted.

    python scripts/convert_trained_agents.py                        # every folder in trained_agents/ppo/
    python scripts/convert_trained_agents.py runs/my_old_run ...
"""

from __future__ import annotations

import argparse
import pickle
from pathlib import Path

from stable_baselines3 import PPO

from agents import runfolder


def old_stats_path(model_path: Path) -> Path:
    return runfolder.stats_path_for(model_path).with_suffix(".pkl")


def convert_pair(model_path: Path) -> None:
    model = PPO.load(model_path, device="cpu")  # trusted input: SB3 unpickles its data entry
    stats_path = old_stats_path(model_path)
    if stats_path.exists():
        with open(stats_path, "rb") as handle:
            stats = pickle.load(handle)  # trusted input
        runfolder.save_stats(stats, runfolder.stats_path_for(model_path), model.num_timesteps)
    runfolder.save_weights(model, model_path)
    if stats_path.exists():
        stats_path.unlink()
    print(f"converted {model_path}")


def convert(folder: Path) -> None:
    runfolder.read_config(folder)  # a run folder we can use afterwards
    for model_path in [folder / "model.zip", folder / "best_model.zip", *sorted(folder.glob("checkpoints/*.zip"))]:
        if model_path.exists():
            convert_pair(model_path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="*", type=Path, help="run folders (default: trained_agents/ppo/*)")
    args = parser.parse_args()
    for folder in args.folders or sorted(p for p in Path("trained_agents/ppo").iterdir() if p.is_dir()):
        convert(folder)


if __name__ == "__main__":
    main()

"""Loading a run folder executes no code from it (issue 18, item 15). Each crafted file carries a pickle that
would create a sentinel file if anything unpickled it."""

import base64
import json
import os
import pickle
import shutil
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import torch
import yaml

import biped_envs  # noqa: F401
from agents.policies import load_ppo
from agents.runfolder import RunFolderError, read_config

ROOT = Path(__file__).resolve().parents[1]
AGENTS = sorted(p for p in (ROOT / "trained_agents" / "ppo").iterdir() if p.is_dir())
WALK = ROOT / "trained_agents" / "ppo" / "CompassGaitWalk-v0_seed0"


class Payload:
    """Unpickling this runs a shell command that creates ``sentinel``."""

    def __init__(self, sentinel: Path) -> None:
        self.sentinel = sentinel

    def __reduce__(self):
        return os.system, (f"touch {self.sentinel}",)


@pytest.fixture
def run(tmp_path):
    return Path(shutil.copytree(WALK, tmp_path / "run"))


@pytest.fixture
def sentinel(tmp_path):
    path = tmp_path / "code_ran"
    yield path
    assert not path.exists(), "loading executed code from the run folder"


def rewrite_zip(path: Path, replace: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path) as archive:
        entries = {name: archive.read(name) for name in archive.namelist()}
    entries.update(replace)
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in entries.items():
            archive.writestr(name, data)


def test_shipped_agents_hold_no_pickles_and_all_load():
    assert len([a for a in AGENTS if "-v0_seed" in a.name]) == 18  # docs/results' agents; -v1 ones beside them
    assert not list((ROOT / "trained_agents").rglob("*.pkl"))
    for folder in AGENTS:
        with zipfile.ZipFile(folder / "model.zip") as archive:
            assert ":serialized:" not in archive.read("data").decode(), folder.name
        policy = load_ppo(folder)
        env = gym.make(policy.env_id)
        action, _ = policy.predict(env.reset(seed=0)[0])
        assert env.action_space.contains(action), folder.name


def test_a_serialized_entry_in_the_model_zip_is_never_unpickled(run, sentinel):
    from stable_baselines3 import PPO

    with zipfile.ZipFile(run / "model.zip") as archive:
        data = json.loads(archive.read("data"))
    data["policy_class"] = {":type:": "<class 'abc.ABCMeta'>",
                            ":serialized:": base64.b64encode(pickle.dumps(Payload(sentinel))).decode()}
    rewrite_zip(run / "model.zip", {"data": json.dumps(data).encode()})
    with pytest.raises(Exception):
        PPO.load(run / "model.zip")  # the crafted zip does run code through SB3's own loader...
    assert sentinel.exists()
    sentinel.unlink()
    load_ppo(run).predict(np.zeros(8))  # ...and none through ours


def test_a_pth_holding_objects_other_than_tensors_is_refused(run, sentinel):
    import io

    buffer = io.BytesIO()
    torch.save({"payload": Payload(sentinel)}, buffer)
    rewrite_zip(run / "model.zip", {"policy.pth": buffer.getvalue()})
    with pytest.raises(RunFolderError, match="model.zip cannot be read"):
        load_ppo(run)


def test_a_vecnormalize_pickle_is_never_read(run, sentinel):
    (run / "vecnormalize.npz").unlink()
    (run / "vecnormalize.pkl").write_bytes(pickle.dumps(Payload(sentinel)))
    with pytest.raises(RunFolderError, match="vecnormalize.npz is missing"):
        load_ppo(run)


def test_statistics_holding_objects_are_refused(run, sentinel):
    with np.load(run / "vecnormalize.npz") as stats:
        arrays = dict(stats)
    arrays["obs_mean"] = np.array([Payload(sentinel)], dtype=object)
    np.savez(run / "vecnormalize.npz", **arrays)
    with pytest.raises(RunFolderError, match="vecnormalize.npz cannot be read"):
        load_ppo(run)


@pytest.mark.parametrize("edit, message", [
    ({"env_id": "this:Foo-v0"}, "unknown env 'this:Foo-v0'"),          # gym.make would import module `this`
    ({"env_id": "CartPole-v1"}, "unknown env 'CartPole-v1'"),          # registered, but not one of ours
    ({"algo": "sac"}, "algo must be one of"),
    ({"hyperparams": {"policy": "stable_baselines3.common.policies:Evil"}}, "policy must be one of"),
    ({"hyperparams": {"policy_class": "x"}}, r"unknown ppo hyperparameters \['policy_class'\]"),
    ({"n_envs": "8"}, "n_envs must be an integer"),
    ({"env_kwargs": [1, 2]}, "env_kwargs must be a mapping"),
])
def test_a_config_naming_anything_but_our_envs_and_known_settings_is_refused(run, edit, message):
    config = yaml.safe_load((run / "config.yml").read_text())
    config.update(edit)
    (run / "config.yml").write_text(yaml.safe_dump(config))
    modules = set(sys.modules)
    with pytest.raises(RunFolderError, match=message):
        load_ppo(run)
    assert "this" not in set(sys.modules) - modules


def test_a_yaml_tag_that_would_run_code_is_refused(run, sentinel):
    (run / "config.yml").write_text(f'env_id: !!python/object/apply:os.system ["touch {sentinel}"]\n')
    with pytest.raises(RunFolderError, match="not valid YAML"):
        read_config(run)


def test_a_checkpoint_record_cannot_name_a_file_outside_the_folder(run, tmp_path):
    """The Monitor files a resume cuts back are named in the checkpoint record: only ``<n>.monitor.csv`` names."""
    from agents.runfolder import Progress
    from agents.train import train

    victim = tmp_path / "victim.monitor.csv"
    victim.write_text('#{"t_start": 0}\nr,l,t\n1.0,2,99.0\n')
    checkpoints = run / "checkpoints"
    checkpoints.mkdir()
    shutil.copy(run / "model.zip", checkpoints / "step_501760.zip")
    shutil.copy(run / "vecnormalize.npz", checkpoints / "step_501760_vecnormalize.npz")
    record = Progress(timesteps=501760, monitor_clocks={"../../victim.monitor.csv": 0.0})
    (checkpoints / "step_501760.json").write_text(record.to_json())
    with pytest.raises(RunFolderError, match="step_501760.json is not a checkpoint record"):
        train("biped_envs/CompassGaitWalk-v0", out=run, resume=True)
    assert victim.read_text().endswith("1.0,2,99.0\n")


def test_weights_that_do_not_fit_the_config_are_refused(run):
    config = yaml.safe_load((run / "config.yml").read_text())
    config["hyperparams"]["policy_kwargs"]["net_arch"] = [32, 32]
    (run / "config.yml").write_text(yaml.safe_dump(config))
    with pytest.raises(RunFolderError, match="does not fit the model of config.yml"):
        load_ppo(run)

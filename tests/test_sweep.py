"""Sweeps: trials from a YAML file on the local process pool and on Ray, retried when their process dies, resumed."""

import csv
import json
import os
import signal
import threading
import time
from pathlib import Path

import pytest
import yaml

from agents.sweep import load_sweep, read_results, run_sweep, trial_id

ENV = "biped_envs/CompassGaitWalk-v0"  # the analytic walker: a few thousand PPO steps take seconds
TINY = {"envs": [ENV], "controllers": ["rule:thesis", "ppo"], "seeds": [0, 1], "budgets": [2048],
        "train": {"eval_freq": 1024, "eval_episodes": 2, "checkpoint_freq": 1024}, "episodes": 3}
COMPARED = ("trial", "status", "timesteps", "success", "return")


def write_sweep(folder: Path, **spec) -> Path:
    path = folder / "sweep.yml"
    path.write_text(yaml.safe_dump({"out": str(folder / "out"), **spec}))
    return path


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("local")
    sweep = load_sweep(write_sweep(folder, **TINY))
    lines = []
    rows = run_sweep(sweep, "local", max_concurrent=2, poll=0.5, log=lines.append)
    return sweep, rows, lines


def test_load_sweep_expands_learners_over_seeds_budgets_and_grid_and_rules_once(tmp_path):
    sweep = load_sweep(write_sweep(tmp_path, envs=[ENV], controllers=["rule:thesis", "ppo"], seeds=[0, 1],
                                   budgets=["5e5"], grid={"learning_rate": [3.0e-4, 1.0e-4]}))
    assert len(sweep.trials) == 1 + 2 * 2
    rule = sweep.trials[0]
    assert (rule.id, rule.seed, rule.budget) == ("CompassGaitWalk-v0_rule-thesis", None, None)
    learners = sweep.trials[1:]
    assert {(t.seed, t.budget, t.hyperparams["learning_rate"]) for t in learners} == \
        {(s, 500_000, lr) for s in (0, 1) for lr in (3.0e-4, 1.0e-4)}
    assert len({t.id for t in sweep.trials}) == len(sweep.trials)
    assert trial_id(ENV, "ppo", 0, 2048, {}, {}) == "CompassGaitWalk-v0_ppo_seed0_t2048"
    assert sweep.out == (tmp_path / "out").resolve()


@pytest.mark.parametrize("spec, message", [
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "sedes": [0]}, "unknown keys"),
    ({"envs": [ENV], "controllers": ["sac"], "budgets": [10]}, "controllers"),
    ({"envs": [ENV], "controllers": ["rule:nope"]}, "rule must be one of"),
    ({"envs": [ENV], "controllers": ["ppo"]}, "budgets"),
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [0]}, "budgets"),
    ({"envs": ["biped_envs/Nope-v0"], "controllers": ["rule:thesis"]}, "unknown env"),
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "grid": {"learning_rat": [1e-3]}}, "grid"),
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "train": {"timesteps": 5}}, "train"),
])
def test_load_sweep_rejects_bad_files_naming_the_key(tmp_path, spec, message):
    with pytest.raises(ValueError, match=message):
        load_sweep(write_sweep(tmp_path, **spec))


def test_local_backend_runs_each_trial_in_its_run_folder_and_tables_them(local_run):
    sweep, rows, _ = local_run
    assert [r["trial"] for r in rows] == [t.id for t in sweep.trials]
    assert all(r["status"] == "ok" and r["attempts"] == 1 for r in rows)
    rule, *learners = rows
    assert rule["success"] == 1.0  # the thesis' rules walk the level-ground task in every episode
    for row in learners:
        folder = Path(row["run"])
        assert row["timesteps"] == 2048 and row["resumed_from"] == 0
        assert {"config.yml", "model.zip", "tb", "checkpoints"} <= {p.name for p in folder.iterdir()}
        assert yaml.safe_load((folder / "config.yml").read_text())["seed"] == row["seed"]
    assert learners[0]["return"] != learners[1]["return"]  # the seeds are different trainings
    with open(sweep.out / "results.csv") as handle:
        table = list(csv.DictReader(handle))
    assert [(r["trial"], float(r["return"])) for r in table] == [(r["trial"], r["return"]) for r in rows]


def test_rerunning_a_sweep_skips_its_finished_trials(local_run):
    sweep, rows, _ = local_run
    stamps = [os.stat(Path(r["run"]) / "result.json").st_mtime_ns for r in rows]
    lines = []
    assert run_sweep(sweep, "local", poll=0.5, log=lines.append) == rows
    assert not [line for line in lines if line.startswith("start")]
    assert [os.stat(Path(r["run"]) / "result.json").st_mtime_ns for r in rows] == stamps


def test_ray_backend_gives_the_local_results(local_run, tmp_path):
    pytest.importorskip("ray")
    local_sweep, local_rows, _ = local_run
    sweep = load_sweep(write_sweep(tmp_path, **TINY))
    rows = run_sweep(sweep, "ray", max_concurrent=2, poll=0.5, log=lambda line: None)
    assert [{k: r[k] for k in COMPARED} for r in rows] == [{k: r[k] for k in COMPARED} for r in local_rows]
    assert all(Path(r["run"]).is_relative_to(sweep.out) for r in rows)


def test_a_killed_trial_is_retried_from_its_checkpoint(tmp_path):
    # 4 envs x 256 steps: rollouts of 1024 steps, a checkpoint after each, no evaluation during training
    sweep = load_sweep(write_sweep(tmp_path, envs=[ENV], controllers=["ppo"], seeds=[0], budgets=[3072], episodes=1,
                                   train={"n_envs": 4, "eval_freq": 10_000, "checkpoint_freq": 1024}))
    folder = sweep.folder(sweep.trials[0])
    killed = []

    def kill_after_first_checkpoint():
        deadline = time.time() + 120
        while time.time() < deadline:
            if (folder / "checkpoints" / "latest.json").exists():
                pid = json.loads((folder / "attempt.json").read_text())["pid"]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.02)

    killer = threading.Thread(target=kill_after_first_checkpoint)
    killer.start()
    lines = []
    [row] = run_sweep(sweep, "local", poll=0.5, log=lines.append)
    killer.join()
    assert killed
    assert row["status"] == "ok" and row["attempts"] == 2
    assert "BrokenProcessPool" in row["error"]
    assert [line for line in lines if line.startswith("FAILED")]
    assert 1024 <= row["resumed_from"] < 3072 and row["timesteps"] == 3072
    assert read_results(sweep) == [row]


def test_the_report_takes_each_task_s_rules_and_finished_learners_kept_as_trained_agents(local_run, tmp_path):
    from agents.experiment import KEPT_FILES, task_policies

    sweep, rows, _ = local_run
    sweep.report = {"keep": str(tmp_path / "kept")}
    finished = {r["trial"] for r in rows if r["controller"] == "ppo" and r["seed"] == 1}  # seed 0 unfinished
    kept = tmp_path / "kept" / "ppo" / "CompassGaitWalk-v0_seed1"
    assert task_policies(sweep, ENV, finished, kept=False) == ["rule:thesis", f"ppo:{kept}"]
    assert all((kept / name).exists() for name in KEPT_FILES)
    assert task_policies(sweep, ENV, set(), kept=True) == ["rule:thesis", f"ppo:{kept}"]

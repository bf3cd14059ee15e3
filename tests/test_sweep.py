"""Sweeps: trials from a YAML file on the local process pool and on Ray, retried when their process dies, resumed."""

import csv
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from agents.sweep import checkpoint_steps, load_sweep, run_sweep, trial_id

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


def test_a_group_s_train_settings_add_to_the_sweep_s_key_by_key(tmp_path):
    top = {"eval_freq": 1000, "plateau": {"min_timesteps": 100}}
    groups = [{"envs": [ENV], "controllers": ["ppo"], "budgets": [10]},
              {"envs": ["biped_envs/CompassGaitStart-v0"], "controllers": ["ppo"], "budgets": [10],
               "train": {"plateau": {"min_timesteps": 10}, "n_envs": 2}}]
    walk, start = load_sweep(write_sweep(tmp_path, train=top, groups=groups)).trials
    assert walk.train == top
    assert start.train == {"eval_freq": 1000, "plateau": {"min_timesteps": 10}, "n_envs": 2}


@pytest.mark.parametrize("spec, message", [
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "sedes": [0]}, "unknown keys"),
    ({"envs": [ENV], "controllers": ["sac"], "budgets": [10]}, "controllers"),
    ({"envs": [ENV], "controllers": ["rule:nope"]}, "rule must be one of"),
    ({"envs": [ENV], "controllers": ["ppo"]}, "budgets"),
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [0]}, "budgets"),
    ({"envs": ["biped_envs/Nope-v0"], "controllers": ["rule:thesis"]}, "unknown env"),
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "grid": {"learning_rat": [1e-3]}}, "grid"),
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "train": {"timesteps": 5}}, "train"),
    ({"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "train": {"plateau": {"patience": 0}}}, "patience"),
    ({"groups": [{"envs": [ENV], "controllers": ["ppo"], "budgets": [10], "train": {"vecc": "dummy"}}]},
     r"groups\[0\].train"),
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


def test_the_report_takes_each_task_s_rules_and_finished_learners_kept_as_trained_agents(local_run, tmp_path):
    from agents.experiment import KEPT_FILES, task_policies

    sweep, rows, _ = local_run
    sweep = dataclasses.replace(sweep, report={"keep": str(tmp_path / "kept")})
    finished = {r["trial"] for r in rows if r["controller"] == "ppo" and r["seed"] == 1}  # seed 0 unfinished
    kept = tmp_path / "kept" / "ppo" / "CompassGaitWalk-v0_seed1"
    assert task_policies(sweep, ENV, finished, kept=False) == ["rule:thesis", f"ppo:{kept}"]
    assert all((kept / name).exists() for name in KEPT_FILES)
    assert task_policies(sweep, ENV, set(), kept=True) == ["rule:thesis", f"ppo:{kept}"]


def alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        return False
    return state != "Z"  # a zombie has exited


def wait_for(condition, driver, log: Path, seconds: float = 120) -> None:
    deadline = time.time() + seconds
    while not condition():
        assert driver.poll() is None and time.time() < deadline, log.read_text()
        time.sleep(0.02)
    time.sleep(0.1)  # a checkpoint is a few files, each written atomically: let the last of them land


def test_a_killed_trial_is_retried_and_a_killed_sweep_resumes_without_redoing_finished_trials(tmp_path):
    # 4 envs x 256 steps: rollouts of 1024 steps, a checkpoint after each, no evaluation during training; the
    # driver is killed with rollouts still to go (a trial that finished training and died before its result.json
    # is train()'s case of resuming a finished run)
    path = write_sweep(tmp_path, envs=[ENV], controllers=["rule:thesis", "ppo"], seeds=[0], budgets=[6144],
                       episodes=1, train={"n_envs": 4, "eval_freq": 10_000, "checkpoint_freq": 1024})
    sweep = load_sweep(path)
    rule, learner = (sweep.folder(t) for t in sweep.trials)
    root, log = Path(__file__).resolve().parent.parent, tmp_path / "driver.log"
    with open(log, "w") as handle:
        driver = subprocess.Popen([sys.executable, "train.py", "sweep", str(path)], cwd=root, stdout=handle,
                                  stderr=subprocess.STDOUT)
    attempt = lambda: json.loads((learner / "attempt.json").read_text())  # noqa: E731
    wait_for(lambda: checkpoint_steps(learner) >= 1024, driver, log)
    os.kill(attempt()["pid"], signal.SIGKILL)  # the trial's worker dies: the driver retries it
    wait_for(lambda: attempt()["attempt"] == 2 and checkpoint_steps(learner) >= 2048 and
             (rule / "result.json").exists(), driver, log)
    assert "FAILED CompassGaitWalk-v0_ppo_seed0_t6144 (attempt 1): BrokenProcessPool" in log.read_text()
    worker = attempt()["pid"]
    driver.kill()  # now the whole sweep dies: its worker must stop too
    driver.wait()
    deadline = time.time() + 30
    while alive(worker):
        assert time.time() < deadline, "the trial's worker outlived its driver"
        time.sleep(0.1)
    assert checkpoint_steps(learner) < 6144 and not (learner / "result.json").exists()
    stamp = os.stat(rule / "result.json").st_mtime_ns
    lines = []
    rule_row, learner_row = run_sweep(sweep, "local", poll=0.5, log=lines.append)
    assert [line for line in lines if line.startswith("start")] == [f"start {sweep.trials[1].id}"], lines
    assert os.stat(rule / "result.json").st_mtime_ns == stamp
    assert learner_row["status"] == "ok" and 2048 <= learner_row["resumed_from"] < 6144
    # its budget, or up to a rollout past it where a resume's checkpoint lay inside a rollout
    assert 6144 <= learner_row["timesteps"] < 6144 + 1024


@pytest.mark.parametrize("name", ["results.yml", "fair.yml"])
def test_the_shipped_sweep_files_load_and_name_only_registered_envs_and_known_controllers(name):
    import gymnasium as gym

    import rule_baselines
    from agents.runfolder import ALGOS

    sweep = load_sweep(Path(__file__).parent.parent / "sweeps" / name)
    assert sweep.trials
    for trial in sweep.trials:
        assert trial.env_id in gym.registry
        if trial.is_rule:
            assert trial.controller.split(":", 1)[1] in rule_baselines.RULES
        else:
            assert trial.controller in ALGOS

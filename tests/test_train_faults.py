"""Training that survives any kill (issue 18, items 8-14): SIGKILL at several points, corrupt and busy run
folders, a full disk. The killed runs are subprocesses that kill themselves at a chosen point (so the kill is
exact and the test cannot be flaky); every resume must leave a folder that reads as if the run had never been
interrupted."""

import errno
import json
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

import biped_envs  # noqa: F401
from agents import runfolder
from agents.config import hyperparams_for
from agents.policies import load_ppo
from agents.runfolder import RunFolderError, checkpoint_steps
from agents.train import train

ENV = "biped_envs/CompassGaitWalk-v0"
ROOT = Path(__file__).resolve().parents[1]
# 2 envs x 64 steps: a rollout is 128 timesteps; checkpoints at 0, 256, 512 and 768 (the end), evaluations every
# 128 timesteps, so that some evaluations fall between a checkpoint and the kill.
TOTAL, CHECKPOINT_FREQ, EVAL_FREQ, N_ENVS = 768, 256, 128, 2
SCHEDULE = {"eval_freq": EVAL_FREQ, "eval_episodes": 1, "checkpoint_freq": CHECKPOINT_FREQ}
EVALUATIONS = list(range(EVAL_FREQ, TOTAL + 1, EVAL_FREQ))

# Run by a subprocess: train, SIGKILLing itself at the point named by argv[2]:
#   step:N   inside the N-th step of the training envs (a step is N_ENVS timesteps)
#   write:F  after writing half of F's temporary file (F a file name, e.g. step_512.zip)
DRIVER = """
import os, signal, sys
from pathlib import Path
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv
from agents import runfolder
from agents.vec_env import SB3VecEnvAdapter
from agents.config import hyperparams_for
from agents.train import train
out, point, total, vec = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
kind, _, value = point.partition(":")
if kind == "step":
    venv_class = {{"batched": SB3VecEnvAdapter, "subproc": SubprocVecEnv}}.get(vec, DummyVecEnv)
    step_wait, calls = venv_class.step_wait, [0]
    def counted(self):
        if self.num_envs == {n_envs}:
            calls[0] += 1
            if calls[0] == int(value):
                os.kill(os.getpid(), signal.SIGKILL)
        return step_wait(self)
    venv_class.step_wait = counted
elif kind == "write":
    write = runfolder._write_durably
    def torn(path, data):
        if path.name == value + ".tmp":
            write(path, data[: len(data) // 2])
            os.kill(os.getpid(), signal.SIGKILL)
        write(path, data)
    runfolder._write_durably = torn
params = hyperparams_for("{env}")
params.update(n_steps=64, batch_size=64, n_epochs=1, n_envs={n_envs})
train("{env}", timesteps=total, seed=0, out=out, hyperparams=params, vec=vec, **{schedule})
""".format(n_envs=N_ENVS, env=ENV, schedule=SCHEDULE)


def killed_run(out: Path, point: str, vec: str = "dummy") -> None:
    """Train in a subprocess that SIGKILLs itself at ``point``."""
    result = subprocess.run([sys.executable, "-c", DRIVER, str(out), point, str(TOTAL), vec], cwd=ROOT,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == -signal.SIGKILL, result.stderr[-2000:]


def tiny_hyperparams() -> dict:
    params = hyperparams_for(ENV)
    params.update(n_steps=64, batch_size=64, n_epochs=1, n_envs=N_ENVS)
    return params


def resume(out: Path, **kwargs) -> Path:
    return train(ENV, out=out, resume=True, **{**SCHEDULE, **kwargs})


def monitor_rows(path: Path) -> list[str]:
    return [line for line in path.read_text().splitlines()[2:] if line]


def evaluations(out: Path) -> dict:
    with np.load(out / "eval" / "evaluations.npz") as data:
        return {key: data[key] for key in data.files}


def tensorboard_steps(out: Path) -> dict[str, list[int]]:
    """Every scalar tag's steps, over all event files in the order they were written."""
    from tensorboard.backend.event_processing.event_file_loader import EventFileLoader

    steps: dict[str, list[int]] = {}
    for path in sorted((out / "tb").rglob("events.out.tfevents.*")):
        for event in EventFileLoader(str(path)).Load():
            for value in event.summary.value:
                steps.setdefault(value.tag, []).append(event.step)
    return steps


def snapshot(out: Path) -> dict:
    """What the killed run left: its evaluations and Monitor rows."""
    found = evaluations(out) if (out / "eval" / "evaluations.npz").exists() else \
        {"timesteps": np.zeros(0, dtype=int), "results": np.zeros((0, 1))}
    return {"evaluations": found,
            "monitor": {p.name: monitor_rows(p) for p in sorted((out / "monitor").glob("*.monitor.csv"))}}


def assert_reads_as_uninterrupted(out: Path, before: dict, checkpoint: int) -> None:
    """The resumed folder: all timesteps, every evaluation, logs without duplicates or steps backwards, a model
    that loads."""
    assert runfolder.read_weights(out / "model.zip").num_timesteps == TOTAL
    assert runfolder.read_stats(out / "vecnormalize.npz", (8,))["timesteps"] == TOTAL
    after = evaluations(out)
    assert after["timesteps"].tolist() == EVALUATIONS
    kept = before["evaluations"]["timesteps"] <= checkpoint
    np.testing.assert_array_equal(after["results"][: kept.sum()], before["evaluations"]["results"][kept])
    clocks = json.loads((out / "checkpoints" / f"step_{checkpoint}.json").read_text())["monitor_clocks"]
    for name, rows in before["monitor"].items():
        table = np.loadtxt(out / "monitor" / name, delimiter=",", skiprows=2, usecols=(0, 1, 2), ndmin=2)
        assert np.all(np.diff(table[:, 2]) >= 0), f"{name}: t goes backwards"
        steps_taken = TOTAL if name == "batched.monitor.csv" else TOTAL // N_ENVS  # all envs, or one
        assert table[:, 1].sum() <= steps_taken, f"{name}: more episode steps than the envs took"
        kept = [row for row in rows if len(row.split(",")) == 4 and float(row.split(",")[2]) <= clocks[name]]
        assert monitor_rows(out / "monitor" / name)[: len(kept)] == kept  # the rows up to the checkpoint, once
    clock = np.loadtxt(out / "wallclock.csv", delimiter=",", skiprows=1, ndmin=2)
    assert clock[:, 0].tolist() == EVALUATIONS and np.all(np.diff(clock[:, 1]) >= 0)
    for tag, steps in tensorboard_steps(out).items():
        assert len(steps) == len(set(steps)), f"TensorBoard {tag}: steps {steps} overlap"
    assert not list(out.rglob("*.tmp"))
    policy = load_ppo(out)
    assert policy.predict(np.zeros(8))[0].shape == (3,)


@pytest.mark.parametrize("point, checkpoint, vec", [
    ("step:20", 0, "dummy"),                  # in the first rollout (timestep 40): back to the step-0 checkpoint
    ("step:330", 512, "dummy"),               # mid-run (timestep 660), after the evaluation at 640
    ("write:step_512.zip", 256, "dummy"),     # while writing a checkpoint: that checkpoint never existed
    ("step:330", 512, "batched"),             # mid-run, the batched env under one VecMonitor
], ids=["first-rollout", "mid-run", "checkpoint-write", "mid-run-batched"])
def test_a_killed_run_resumes_as_if_never_interrupted(tmp_path, capfd, point, checkpoint, vec):
    out = tmp_path / "run"
    killed_run(out, point, vec)
    assert max(checkpoint_steps(out / "checkpoints")) == checkpoint
    before = snapshot(out)
    resume(out)
    assert f"resuming {out} from checkpoints/step_{checkpoint}" in capfd.readouterr().err
    assert_reads_as_uninterrupted(out, before, checkpoint)


def test_a_run_killed_after_learning_writes_its_final_model_on_resume(tmp_path, capfd):
    out = tmp_path / "run"
    killed_run(out, "write:model.zip")
    assert not (out / "model.zip").exists() and max(checkpoint_steps(out / "checkpoints")) == TOTAL
    before = snapshot(out)
    resume(out)
    assert "partial files left by an interrupted write: model.zip.tmp, vecnormalize.npz.tmp" in capfd.readouterr().err
    assert_reads_as_uninterrupted(out, before, TOTAL)


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("finished") / "run"
    train(ENV, timesteps=TOTAL, seed=0, out=out, hyperparams=tiny_hyperparams(), **SCHEDULE)
    return out


def folder_bytes(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()
            and p.name != ".lock"}


def test_resuming_a_finished_run_says_it_is_complete_and_changes_nothing(finished_run, capfd):
    before = folder_bytes(finished_run)
    resume(finished_run)
    assert "is complete (768 timesteps)" in capfd.readouterr().err
    assert folder_bytes(finished_run) == before


def copy_run(run: Path, target: Path) -> Path:
    import shutil

    shutil.copytree(run, target)
    return target


def test_resume_without_checkpoints_keeps_the_run_and_removes_temporaries(finished_run, tmp_path):
    out = copy_run(finished_run, tmp_path / "run")
    import shutil

    shutil.rmtree(out / "checkpoints")
    (out / "model.zip.tmp").write_bytes(b"")
    before = {k: v for k, v in folder_bytes(out).items() if not k.endswith(".tmp")}
    with pytest.raises(RunFolderError, match="no checkpoint .* --overwrite"):
        resume(out)
    assert folder_bytes(out) == before  # model.zip, best_model.zip, the evaluations: all kept; the tmp gone


@pytest.mark.parametrize("damage", ["truncated zip", "bad json", "missing vecnormalize", "wrong step count"])
def test_a_corrupt_newest_checkpoint_falls_back_to_the_previous_one(finished_run, tmp_path, capfd, damage):
    out = copy_run(finished_run, tmp_path / "run")
    newest = out / "checkpoints" / f"step_{TOTAL}"
    (out / "model.zip").unlink()
    if damage == "truncated zip":
        newest.with_suffix(".zip").write_bytes(newest.with_suffix(".zip").read_bytes()[:1000])
    elif damage == "bad json":
        newest.with_suffix(".json").write_text('{"timesteps": 768, "seco')
    elif damage == "missing vecnormalize":
        (out / "checkpoints" / f"step_{TOTAL}_vecnormalize.npz").unlink()
    else:
        newest.with_suffix(".zip").write_bytes((out / "checkpoints" / "step_512.zip").read_bytes())
    before = snapshot(out)
    resume(out)
    err = capfd.readouterr().err
    assert "skipped a checkpoint: " in err and "from checkpoints/step_512 (512 timesteps)" in err
    assert_reads_as_uninterrupted(out, before, 512)


def test_a_truncated_monitor_row_is_dropped_on_resume(finished_run, tmp_path):
    out = copy_run(finished_run, tmp_path / "run")
    (out / "model.zip").unlink()  # killed after its last checkpoint: the resume writes the final model
    monitor = out / "monitor" / "0.monitor.csv"
    monitor.write_text(monitor.read_text() + "12.5,4")  # a row cut off by the kill
    before = snapshot(out)
    resume(out)
    assert "12.5,4" not in monitor.read_text()
    assert_reads_as_uninterrupted(out, before, TOTAL)


def test_a_resume_that_cannot_start_leaves_config_yml_as_it_was(finished_run, tmp_path):
    out = copy_run(finished_run, tmp_path / "run")
    for path in (out / "checkpoints").glob("*.zip"):
        path.write_bytes(b"PK\x03\x04 not a zip")
    config = (out / "config.yml").read_bytes()
    with pytest.raises(RunFolderError, match="no checkpoint"):
        resume(out, timesteps=2 * TOTAL)  # would extend the run, if it could start
    assert (out / "config.yml").read_bytes() == config


def test_a_second_training_on_a_folder_in_use_is_refused(finished_run, tmp_path):
    out = copy_run(finished_run, tmp_path / "run")
    with runfolder.locked(out):
        with pytest.raises(RunFolderError, match="in use by another training"):
            resume(out, timesteps=2 * TOTAL)
    second = subprocess.run([sys.executable, "-c", "import fcntl, sys; h = open(sys.argv[1], 'a');"
                             "fcntl.flock(h, fcntl.LOCK_EX | fcntl.LOCK_NB)", str(out / ".lock")], cwd=ROOT)
    assert second.returncode == 0  # released again


def test_a_fresh_training_into_a_run_folder_is_refused_unless_overwrite(finished_run, tmp_path):
    out = copy_run(finished_run, tmp_path / "run")
    rows = monitor_rows(out / "monitor" / "0.monitor.csv")
    with pytest.raises(RunFolderError, match="already holds a run .*--resume.*--overwrite"):
        train(ENV, timesteps=128, out=out, hyperparams=tiny_hyperparams(), **SCHEDULE)
    assert monitor_rows(out / "monitor" / "0.monitor.csv") == rows
    train(ENV, timesteps=128, out=out, hyperparams=tiny_hyperparams(), overwrite=True, **SCHEDULE)
    assert checkpoint_steps(out / "checkpoints") == [128, 0]
    assert yaml.safe_load((out / "config.yml").read_text())["timesteps"] == 128


def test_a_full_disk_stops_training_with_the_last_good_checkpoint_intact(tmp_path, monkeypatch):
    """A write that fails with ENOSPC (as on a full tmpfs) half-way through the checkpoint at 512."""
    out = tmp_path / "run"
    write = runfolder._write_durably

    def disk_full_at_512(path, data):
        if path.name == "step_512.zip.tmp":
            write(path, data[: len(data) // 2])
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        write(path, data)

    monkeypatch.setattr(runfolder, "_write_durably", disk_full_at_512)
    with pytest.raises(RunFolderError, match="disk full .* at step 512 .*last good checkpoint: checkpoints/step_256"):
        train(ENV, timesteps=TOTAL, seed=0, out=out, hyperparams=tiny_hyperparams(), **SCHEDULE)
    monkeypatch.setattr(runfolder, "_write_durably", write)
    assert not list(out.rglob("*.tmp"))
    assert runfolder.read_weights(out / "checkpoints" / "step_256.zip").num_timesteps == 256
    before = snapshot(out)
    resume(out)  # once there is space again
    assert_reads_as_uninterrupted(out, before, 256)


def test_the_best_model_is_written_atomically(tmp_path, monkeypatch):
    """A full disk while replacing best_model.zip leaves the previous best model whole."""
    out = tmp_path / "run"
    write, writes = runfolder._write_durably, []

    def disk_full_on_second_best(path, data):
        if path.name == "best_model.zip.tmp":
            writes.append(path)
            if len(writes) == 2:
                write(path, data[:100])
                raise OSError(errno.ENOSPC, "No space left on device")
        write(path, data)

    rewards = iter([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])  # every evaluation a new best
    monkeypatch.setattr("agents.train.evaluate_policy", lambda *a, **k: ([next(rewards)], [10]))
    monkeypatch.setattr(runfolder, "_write_durably", disk_full_on_second_best)
    with pytest.raises(RunFolderError, match="disk full"):
        train(ENV, timesteps=TOTAL, seed=0, out=out, hyperparams=tiny_hyperparams(), **SCHEDULE)
    assert runfolder.read_weights(out / "best_model.zip").num_timesteps == EVAL_FREQ
    assert runfolder.read_stats(out / "best_vecnormalize.npz", (8,))["timesteps"] == EVAL_FREQ  # still a pair
    assert not list(out.rglob("*.tmp"))


def test_the_checkpoint_interval_is_a_command_line_option(monkeypatch, tmp_path):
    import agents.train
    import train as cli

    seen = {}  # train.py imports agents.train.train when it runs (its sweep workers set their threads first)
    monkeypatch.setattr(agents.train, "train", lambda *args, **kwargs: seen.update(kwargs) or tmp_path)
    monkeypatch.setattr(sys, "argv", ["train.py", "--env", ENV, "--checkpoint-freq", "1000", "--overwrite"])
    cli.main()
    assert seen["checkpoint_freq"] == 1000 and seen["overwrite"] is True


def test_default_outputs_are_under_runs_and_ignored_by_git():
    for path in ("runs/CompassGaitWalk-v0_ppo_seed0/model.zip", "runs/eval/report.md", "runs/demo/eval/x.mp4"):
        assert subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT).returncode == 0, path
    readme = (ROOT / "README.md").read_text()
    assert "runs/" in readme and "under the current directory" in readme

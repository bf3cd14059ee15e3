"""``python -m agents.evaluate`` checks every argument before any work and says what is wrong in one line
(issue 18, item 16)."""

import re
import shutil
from pathlib import Path

import pytest

import biped_envs  # noqa: F401
from agents import evaluate as evaluation
from agents.policies import parse_policy

ROOT = Path(__file__).resolve().parents[1]
WALK = ROOT / "trained_agents" / "ppo" / "CompassGaitWalk-v0_seed0"


@pytest.fixture
def no_episodes(monkeypatch):
    """Fail the test if any episode is run (the argument should have been refused before)."""
    def refuse(*args, **kwargs):
        raise AssertionError("an episode ran before the arguments were checked")

    monkeypatch.setattr(evaluation, "run_episodes", refuse)
    monkeypatch.setattr(evaluation, "run_episode", refuse)


def refused(argv: list[str], capsys) -> str:
    """Run the CLI; it must exit with status 2 and one error line; returns that line."""
    with pytest.raises(SystemExit) as exit_info:
        evaluation.main(argv)
    assert exit_info.value.code == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if "error:" in line]
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("extra, message", [
    (["--env", "biped_envs/FootedWalkerWalk-v0", "--policies", f"ppo:{WALK}"],
     "trained on biped_envs/CompassGaitWalk-v0, not biped_envs/FootedWalkerWalk-v0: pass --transfer"),
    (["--env", "biped_envs/KneeWalkerWalk-v0", "--policies", f"ppo:{WALK}", "--transfer"],
     r"observations of shape \(8,\); biped_envs/KneeWalkerWalk-v0 has \(12,\)"),
    (["--env", "biped_envs/CompassGaitWalk-v0", "--policies", "rule:thesis", "--env-kwargs", "[1, 2]"],
     "--env-kwargs: must be a JSON object"),
    (["--env", "biped_envs/CompassGaitWalk-v0", "--policies", "rule:thesis", "--env-kwargs", "{oops"],
     "--env-kwargs: not JSON"),
    (["--env", "biped_envs/CompassGaitWalk-v0", "--policies", "rule:thesis", "--env-kwargs", '{"nope": 1}'],
     "env_kwargs: .*nope"),
    (["--env", "biped_envs/CompassGaitRecover-v0", "--policies", "rule:thesis", "--push-forces", "20", "nan"],
     "push forces must be finite magnitudes >= 0"),
    (["--env", "biped_envs/CompassGaitRecover-v0", "--policies", "rule:thesis", "--push-forces", "-5"],
     "push forces must be finite magnitudes >= 0"),
    (["--env", "biped_envs/CompassGaitWalk-v0", "--policies", "rule:thesis", "--episodes", "0"],
     "episodes must be an integer >= 1"),
    (["--env", "biped_envs/CompassGaitWalk-v0", "--policies", "rule:thesis", "--push-episodes", "0"],
     "push_episodes must be an integer >= 1"),
    (["--env", "biped_envs/Nope-v0", "--policies", "rule:thesis"], "unknown env 'biped_envs/Nope-v0'"),
    (["--env", "CartPole-v1", "--policies", "rule:thesis"], "unknown env 'CartPole-v1'"),
    (["--env", "biped_envs/CompassGaitWalk-v0", "--policies", "rule:nope"], "rule must be one of"),
    (["--env", "biped_envs/CompassGaitWalk-v0", "--policies", "ppo:/nonexistent/run*"], "no run matches"),
])
def test_a_bad_argument_is_refused_in_one_line_before_any_work(tmp_path, capsys, no_episodes, extra, message):
    out = tmp_path / "out"
    line = refused([*extra, "--out", str(out), "--no-video"], capsys)
    assert re.search(message, line), line
    assert not out.exists()


def test_a_policy_without_its_statistics_is_refused(tmp_path, capsys, no_episodes):
    run = Path(shutil.copytree(WALK, tmp_path / "run"))
    (run / "vecnormalize.npz").unlink()
    line = refused(["--env", "biped_envs/CompassGaitWalk-v0", "--policies", f"ppo:{run}",
                    "--out", str(tmp_path / "out")], capsys)
    assert "vecnormalize.npz is missing" in line


def test_an_absolute_glob_names_every_seed():
    spec = parse_policy(f"ppo:{WALK.parent}/CompassGaitWalk-v0_seed*")
    assert [run.name for run in spec.runs] == [f"CompassGaitWalk-v0_seed{k}" for k in range(3)]


def test_a_failure_during_the_work_leaves_no_output_folder(tmp_path, monkeypatch):
    def crash(*args, **kwargs):
        raise RuntimeError("crashed half-way")

    monkeypatch.setattr(evaluation.plots, "phase_portraits", crash)
    out = tmp_path / "out"
    with pytest.raises(RuntimeError):
        evaluation.evaluate("biped_envs/CompassGaitWalk-v0", ["rule:thesis"], episodes=1, out=out, video=False)
    assert not out.exists()


def test_transfer_evaluates_a_policy_on_another_walker_with_the_same_spaces(tmp_path):
    out = evaluation.evaluate("biped_envs/FootedWalkerWalk-v0", [f"ppo:{WALK}"], episodes=1, out=tmp_path / "out",
                              video=False, transfer=True)
    assert "ppo:" in (out / "report.md").read_text()

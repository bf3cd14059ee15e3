"""The plateau stop of agents.plateau: its criterion on hand-made curves, and a run that stops and stays stopped."""

import numpy as np
import pytest
import yaml

from agents.plateau import PlateauStop
from agents.runfolder import checkpoint_steps, read_weights
from agents.train import train
from tests.test_agents import ENV, tiny_hyperparams


def steps(n, every=10):
    return [every * (k + 1) for k in range(n)]


@pytest.mark.parametrize("success, window, patience, expected", [
    ([0.0, 0.0, 0.2, 0.2, 0.2], 1, 2, True),    # the last 2 (0.2, 0.2) gain nothing over the best before (0.2)
    ([0.0, 0.0, 0.0, 0.1, 0.2], 1, 2, False),   # 0.2 > 0.0 + 0.05: still improving
    ([0.0, 0.0, 0.0, 0.04, 0.05], 1, 2, True),  # within the tolerance of 0.05
    ([0.0, 0.0, 0.0, 0.0], 1, 4, False),         # too short for the patience: nothing before the last 4
    ([0.0, 0.6, 0.0, 0.6, 0.0, 0.6], 2, 2, True),  # smoothed: 0.3 everywhere, no gain
    ([0.0, 0.6, 0.0, 0.6, 0.0, 0.6], 1, 2, True),  # raw: 0.6 again is no gain over the earlier 0.6
    ([0.0, 0.0, 0.0, 0.0, 0.9, 1.0], 1, 9, True),   # perfect success: nothing left to gain
    ([0.0, 0.0, 0.0, 0.0, 0.9, 1.0], 2, 9, False),  # smoothed 0.95 is not perfect, and too short to stop
])
def test_criterion_on_hand_made_curves(success, window, patience, expected):
    stop = PlateauStop(min_timesteps=0, patience=patience, window=window, tolerance=0.05)
    assert stop.reached(steps(len(success)), success) is expected


def test_no_stop_before_the_minimum_timesteps():
    stop = PlateauStop(min_timesteps=50, patience=1, window=1)
    assert not stop.reached(steps(4), [0.0] * 4)   # last evaluation at 40 steps
    assert stop.reached(steps(5), [0.0] * 5)       # at 50
    assert stop.reached(steps(3), [1.0] * 3)       # perfect success stops before the minimum
    assert not PlateauStop(min_timesteps=50, window=3).reached(steps(3), [1.0, 1.0, 0.9])


@pytest.mark.parametrize("config, name", [({"patience": 0}, "patience"), ({"window": 2.5}, "window"),
                                          ({"min_timesteps": -1}, "min_timesteps"), ({"tolerance": 1.0}, "tolerance"),
                                          ({"paitence": 3}, "keys among")])
def test_bad_criterion_is_refused_by_name(config, name):
    with pytest.raises(ValueError, match=name):
        PlateauStop.from_config(config)


def test_a_run_stops_at_its_plateau_and_a_resume_leaves_it(tmp_path):
    out = tmp_path / "walk"
    # Rollouts of 2 × 64 steps, an evaluation every 128: patience 1 with tolerance 0.99 stops at the second one
    # (or at the first if its one episode succeeds, which a fresh policy does not).
    plateau = {"min_timesteps": 0, "patience": 1, "window": 1, "tolerance": 0.99}
    train(ENV, timesteps=1024, seed=0, out=out, eval_freq=128, eval_episodes=1, checkpoint_freq=512,
          hyperparams=tiny_hyperparams(), plateau=plateau)
    assert read_weights(out / "model.zip").num_timesteps == 256
    assert max(checkpoint_steps(out / "checkpoints")) == 256
    assert yaml.safe_load((out / "config.yml").read_text())["plateau"] == {**plateau, "min_timesteps": 0}
    assert np.load(out / "eval" / "evaluations.npz")["timesteps"].tolist() == [128, 256]
    train(ENV, out=out, resume=True, eval_freq=128, eval_episodes=1, checkpoint_freq=512)
    assert max(checkpoint_steps(out / "checkpoints")) == 256  # complete: nothing trained again
    train(ENV, timesteps=768, out=out, resume=True, eval_freq=128, eval_episodes=1, checkpoint_freq=512)
    assert max(checkpoint_steps(out / "checkpoints")) == 256  # within the budget of 1024: still complete
    # A budget beyond the configured one extends the run past its plateau, to the new budget.
    train(ENV, timesteps=1280, out=out, resume=True, eval_freq=128, eval_episodes=1, checkpoint_freq=512)
    assert read_weights(out / "model.zip").num_timesteps == 1280


def test_the_minimum_holds_the_stop_off(tmp_path):
    out = tmp_path / "walk"
    plateau = {"min_timesteps": 384, "patience": 1, "window": 1, "tolerance": 0.99}
    train(ENV, timesteps=2048, seed=0, out=out, eval_freq=128, eval_episodes=1, checkpoint_freq=512,
          hyperparams=tiny_hyperparams(), plateau=plateau)
    assert read_weights(out / "model.zip").num_timesteps == 384


def test_the_report_uses_the_same_criterion():
    from agents.evaluate import has_plateaued

    timesteps = np.arange(1, 15) * 20_000
    rising = np.linspace(0.0, 0.65, 14)  # +0.05 an evaluation: the 3-mean gains 0.5 over the last 10
    flat = np.r_[0.0, np.full(13, 0.6)]  # levelled at 0.6 for 13 evaluations
    assert not has_plateaued({"timesteps": timesteps, "success": rising})
    assert has_plateaued({"timesteps": timesteps, "success": flat})
    assert not has_plateaued({"timesteps": timesteps, "success": np.full(14, np.nan)})  # success not logged

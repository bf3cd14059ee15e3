"""When a learner stops: at its budget, or earlier once its evaluation success has levelled off.

The criterion, on the evaluation success rates ``s_1 … s_n`` logged every ``eval_freq`` steps: smooth them over
``window`` evaluations (``w_k`` = mean of ``s_{k-window+1} … s_k``); the run has plateaued at evaluation ``n`` once
``w_n`` is 1 (nothing left to gain), or once it has at least ``min_timesteps`` steps and no ``w_k`` of the last
``patience`` evaluations exceeds the best ``w_k`` before them by more than ``tolerance``. Success, not return, is the
measure because success is what the comparison reports; the window averages the few episodes of each evaluation.
It is SB3's ``StopTrainingOnNoModelImprovement`` (patience after a minimum) applied to smoothed success, with a
minimum in timesteps so that a learner that sits at 0 before it finds the gait gets that long to find it.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from biped_envs.models.params import check_integer, check_range

KEYS = ("min_timesteps", "patience", "window", "tolerance")


@dataclass(frozen=True)
class PlateauStop:
    min_timesteps: int = 200_000
    patience: int = 10
    window: int = 3
    tolerance: float = 0.05

    def __post_init__(self) -> None:
        for name, low in (("min_timesteps", 0), ("patience", 1), ("window", 1)):
            object.__setattr__(self, name, check_integer(f"plateau.{name}", getattr(self, name), low))
        object.__setattr__(self, "tolerance", check_range("plateau.tolerance", self.tolerance, 0.0, 1.0,
                                                          high_open=True))

    @classmethod
    def from_config(cls, config) -> PlateauStop | None:
        """``None`` (run to the budget) or a mapping of some of ``KEYS``."""
        if config is None:
            return None
        if not isinstance(config, dict) or set(config) - set(KEYS):
            raise ValueError(f"plateau must be a mapping with keys among {list(KEYS)}, got {config!r}")
        return cls(**config)

    def as_config(self) -> dict:
        return asdict(self)

    def reached(self, timesteps, success) -> bool:
        """Whether the run with evaluations at ``timesteps`` and success rates ``success`` has plateaued."""
        success = np.asarray(success, dtype=float)
        if len(success) < self.window:
            return False
        smooth = np.convolve(success, np.ones(self.window) / self.window, mode="valid")
        if smooth[-1] >= 1.0 - 1e-12:  # perfect: nothing left to gain, however few the steps
            return True
        if timesteps[-1] < self.min_timesteps or len(smooth) <= self.patience:
            return False
        return bool(smooth[-self.patience:].max() <= smooth[:-self.patience].max() + self.tolerance + 1e-12)

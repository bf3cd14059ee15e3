"""Rule ``passive``: zero torque everywhere — the passive dynamic walker on a slope (thesis ch. 3.5)."""

from __future__ import annotations

import numpy as np

from rule_baselines.base import RulePolicy


class PassivePolicy(RulePolicy):
    name = "passive"

    def torques(self, obs: np.ndarray) -> np.ndarray:
        return np.zeros(3)

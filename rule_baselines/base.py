"""What every rule policy shares: stable-baselines3's ``predict`` on single or batched observations.

A rule is built from the environment it will run in (it reads the walker's parameters and torque limits from
``env.unwrapped``) and at run time sees only the observation, as a learned policy does. A rule may remember what
it saw (``memory_size`` numbers per env, e.g. the control steps since the last heel strike); it keeps them in
SB3's ``state``, as a recurrent policy does: pass the returned ``state`` back with the next observation and
``episode_start`` True at an episode's first step (``stable_baselines3.common.evaluation.evaluate_policy`` and
``biped_envs.evaluation.episode_actor`` do). Such a rule refuses a call without ``state`` other than an episode's
first (a ValueError): without its memory it would be a different controller from the one the report measures.
Subclasses implement ``torques(obs)`` (``torques_with_memory(obs, memory)`` when they remember): the physical
torques (N·m) ``[hip, stance_ankle, trailing_ankle]`` in the convention of docs/conventions.md for one
observation; ``predict`` normalises them by the env's torque limits (saturating at ±1, as the actuators would).

Knees and torso. The thesis' rules are written for straight legs. On the MuJoCo knee and torso walkers (action
entries 3–5: stance knee, swing knee, torso; observations 8–13) every rule gets the same knee gait
(:class:`rule_baselines.limbs.KneeGait`), which makes those walkers behave as the straight-legged walker the rule
assumes: the stance knee locked straight, the swing knee flexed for ground clearance (the role of the compass
gait's ignored scuffing, thesis §3.4.1) and straight before it lands, both knees straight in double support, the
torso upright. The rule's hip torque is applied as it asks, except where the swing knee could not follow it.
"""

from __future__ import annotations

import numpy as np

from biped_envs.models.params import CompassGaitParams
from rule_baselines.limbs import KneeGait

# Observation layout of the walker envs (CompassGaitEnv's docstring; the MuJoCo env's for entries 8–13).
OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW, OBS_BETA, OBS_DBETA, OBS_DOUBLE, OBS_HEEL_RAISED = range(8)
OBS_STANCE_KNEE, OBS_SWING_KNEE, OBS_DSTANCE_KNEE, OBS_DSWING_KNEE, OBS_TORSO, OBS_DTORSO = range(8, 14)
#: Action entries of the leg torques every rule computes; knee and torso torques follow them.
N_LEG_TORQUES = 3
#: The walkers a rule can be built for: the analytic compass gait, and the MuJoCo walkers (``walker_kind``).
WALKER_KINDS = ("analytic", "compass", "footed", "knee", "torso")


def walker_kind(env) -> str:
    """Which walker ``env`` simulates: one of :data:`WALKER_KINDS`."""
    return getattr(env.unwrapped, "walker_kind", "analytic")


class RulePolicy:
    """Base class: a scripted policy with the stable-baselines3 ``predict`` interface."""

    name = "rule"
    #: Numbers a rule carries from one control step to the next, per env (SB3's ``state``); 0: memoryless.
    memory_size = 0

    def __init__(self, env) -> None:
        base = env.unwrapped
        self.params: CompassGaitParams = base.params
        # The first three action entries of every walker env are hip, stance ankle, trailing ankle; knee and torso
        # walkers add stance knee, swing knee (and torso), which the knee gait drives.
        self.torque_limits = np.asarray(base.torque_limits, dtype=np.float64)
        self.n_actions = len(self.torque_limits)
        self.walker_kind = walker_kind(env)
        has_knees = self.walker_kind in ("knee", "torso")
        self.limbs = KneeGait.for_walker(base.walker_params, self.torque_limits[3]) if has_knees else None
        self.action_space = env.action_space
        self.observation_space = env.observation_space

    def torques(self, obs: np.ndarray) -> np.ndarray:
        """The leg torques for one observation (memoryless rules)."""
        raise NotImplementedError

    def torques_with_memory(self, obs: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """The leg torques for one observation of a rule with ``memory_size`` > 0; update ``memory`` in place."""
        raise NotImplementedError

    def trailing_foot_leaves(self, obs: np.ndarray) -> bool:
        """Both feet down: should the trailing foot leave the ground now? On a knee walker its knee then flexes (the
        rule's toe lift alone would drag a straight leg's foot); by default it stays down until single support."""
        return False

    def torso_lean(self, obs: np.ndarray) -> float:
        """Torso walkers: the pitch (rad, forward > 0) the torso is servoed to; upright by default."""
        return 0.0

    def limb_torques(self, obs: np.ndarray, leg_torques: np.ndarray, extra: int, memory) -> np.ndarray:
        """Knee and torso walkers: the actuator torques for the rule's (saturated) leg torques, from the limb law;
        ``memory``: the rule's memory after this step (None for memoryless rules)."""
        return self.limbs.torques(obs, leg_torques, extra, lift_trailing=self.trailing_foot_leaves(obs),
                                  torso_lean=self.torso_lean(obs))

    def initial_memory(self) -> np.ndarray:
        """The memory of one env at the start of an episode."""
        return np.zeros(self.memory_size)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Actions for one observation ``(n_obs,)`` or a batch ``(n, n_obs)``, and the state to pass back with the
        next call (memoryless rules pass ``state`` through)."""
        obs = np.asarray(observation, dtype=np.float64)
        batch = obs.reshape(-1, obs.shape[-1])
        n = batch.shape[0]
        memory = self._memory(state, episode_start, n) if self.memory_size else None
        actions = np.empty((n, self.n_actions), dtype=np.float32)
        extra = self.n_actions - N_LEG_TORQUES
        for i, row in enumerate(batch):
            torques = self.torques(row) if memory is None else self.torques_with_memory(row, memory[i])
            if extra:
                # The limb law reacts to the hip torque the actuator will apply: the rule's, saturated.
                applied = np.clip(torques, -self.torque_limits[:N_LEG_TORQUES], self.torque_limits[:N_LEG_TORQUES])
                torques = self.limb_torques(row, applied, extra, None if memory is None else memory[i])
            actions[i] = self.normalise(torques)
        if memory is not None:
            state = memory if obs.ndim == 2 else memory[0]
        return (actions if obs.ndim == 2 else actions[0]), state

    def _memory(self, state, episode_start, n: int) -> np.ndarray:
        if state is None:
            if episode_start is None or not np.all(episode_start):
                raise ValueError(
                    f"rule {self.name!r} on this walker remembers what it saw (memory_size {self.memory_size}): pass "
                    "the state it returns back in, with episode_start True at each episode's first step, as for a "
                    "recurrent SB3 policy: `action, state = policy.predict(obs, state=state, episode_start=start)` "
                    "(state None and start [True] at the first step; or biped_envs.evaluation.episode_actor)")
            return np.tile(self.initial_memory(), (n, 1))
        memory = np.array(state, dtype=np.float64).reshape(n, self.memory_size)
        if episode_start is not None:
            memory[np.asarray(episode_start, dtype=bool).reshape(n)] = self.initial_memory()
        return memory

    def normalise(self, torques: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            scaled = np.where(self.torque_limits > 0, torques / self.torque_limits, 0.0)
        return np.clip(scaled, -1.0, 1.0)

"""What every rule policy shares: stable-baselines3's ``predict`` on single or batched observations.

A rule is built from the environment it will run in (it reads the walker's parameters and torque limits from
``env.unwrapped``) and at run time sees only the observation, as a learned policy does. A rule may remember what
it saw (``memory_size`` numbers per env, e.g. the control steps since the last heel strike); it keeps them in
SB3's ``state``, as a recurrent policy does: pass the returned ``state`` back with the next observation and
``episode_start`` at resets (``stable_baselines3.common.evaluation.evaluate_policy`` and
``biped_envs.evaluation.episode_actor`` do). Called without ``state`` such a rule starts from empty memory at every
call. Subclasses implement ``torques(obs)`` (``torques_with_memory(obs, memory)`` when they remember): the
physical torques (N·m) ``[hip, stance_ankle, trailing_ankle]`` in the convention of docs/conventions.md for one
observation; ``predict`` normalises them by the env's torque limits (saturating at ±1, as the actuators would).

Knees and torso. The thesis' rules are written for straight legs. On the MuJoCo knee and torso walkers (action
entries 3–5: stance knee, swing knee, torso; observations 8–13) every rule gets the same :class:`LimbServos`,
which make those walkers behave as the straight-legged walker the rule assumes: the stance knee is pressed
against its straight stop, the swing knee flexes while its foot is behind the stance foot (ground clearance, the
role of the compass gait's ignored scuffing, thesis §3.4.1) and is straightened once the foot passes it, before
it lands; in double support both knees are straight; the torso is servoed upright. The hip, ankle and push-off
laws of the rule are unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from biped_envs.models.params import CompassGaitParams

# Observation layout of the walker envs (CompassGaitEnv's docstring; the MuJoCo env's for entries 8–13).
OBS_TH_ST, OBS_TH_SW, OBS_DTH_ST, OBS_DTH_SW, OBS_BETA, OBS_DBETA, OBS_DOUBLE, OBS_HEEL_RAISED = range(8)
OBS_STANCE_KNEE, OBS_SWING_KNEE, OBS_DSTANCE_KNEE, OBS_DSWING_KNEE, OBS_TORSO, OBS_DTORSO = range(8, 14)
#: Action entries of the leg torques every rule computes; knee and torso torques follow them.
N_LEG_TORQUES = 3


@dataclass(frozen=True)
class LimbServos:
    """Knee and torso torques (N·m) that keep a knee or torso walker close to the straight-legged walker.

    Attributes:
        knee_hold: torque pressing the stance knee against its straight stop (extending, so negative on the knee).
        knee_stiffness, knee_damping: the knees' PD towards their target flexion (N·m/rad, N·m·s/rad); with the
            2 kg foot at 0.5 m below the knee (0.5 kg·m²) a natural frequency of 17 rad/s, critically damped.
        swing_flexion: the swing knee's target flexion (rad) while its foot is behind the stance foot.
        torso_stiffness, torso_damping: the torso's PD towards upright; the stiffness exceeds the 5 kg torso's
            gravity moment per radian (24.5 N·m/rad), so it stands.
    """

    knee_hold: float = 10.0
    knee_stiffness: float = 150.0
    knee_damping: float = 17.0
    swing_flexion: float = 0.6
    torso_stiffness: float = 100.0
    torso_damping: float = 22.0

    def torques(self, obs: np.ndarray, n: int) -> list[float]:
        """The first ``n`` of (stance knee, swing knee, torso) for one observation."""
        double = obs[OBS_DOUBLE] > 0.5
        swing_foot_behind = obs[OBS_TH_SW] > obs[OBS_TH_ST]
        swing_target = self.swing_flexion if swing_foot_behind and not double else 0.0
        stance = (-self.knee_hold - self.knee_stiffness * obs[OBS_STANCE_KNEE]
                  - self.knee_damping * obs[OBS_DSTANCE_KNEE])
        swing = self.knee_stiffness * (swing_target - obs[OBS_SWING_KNEE]) - self.knee_damping * obs[OBS_DSWING_KNEE]
        torques = [stance, swing]
        if n > 2:
            torques.append(-self.torso_stiffness * obs[OBS_TORSO] - self.torso_damping * obs[OBS_DTORSO])
        return torques[:n]


class RulePolicy:
    """Base class: a scripted policy with the stable-baselines3 ``predict`` interface."""

    name = "rule"
    #: Numbers a rule carries from one control step to the next, per env (SB3's ``state``); 0: memoryless.
    memory_size = 0

    def __init__(self, env) -> None:
        base = env.unwrapped
        self.params: CompassGaitParams = base.params
        # The first three action entries of every walker env are hip, stance ankle, trailing ankle; knee and torso
        # walkers add stance knee, swing knee (and torso), which the limb servos drive.
        self.torque_limits = np.asarray(base.torque_limits, dtype=np.float64)
        self.n_actions = len(self.torque_limits)
        self.limbs = LimbServos()
        self.action_space = env.action_space
        self.observation_space = env.observation_space

    def torques(self, obs: np.ndarray) -> np.ndarray:
        """The leg torques for one observation (memoryless rules)."""
        raise NotImplementedError

    def torques_with_memory(self, obs: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """The leg torques for one observation of a rule with ``memory_size`` > 0; update ``memory`` in place."""
        raise NotImplementedError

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
                torques = np.concatenate([torques, self.limbs.torques(row, extra)])
            actions[i] = self.normalise(torques)
        if memory is not None:
            state = memory if obs.ndim == 2 else memory[0]
        return (actions if obs.ndim == 2 else actions[0]), state

    def _memory(self, state, episode_start, n: int) -> np.ndarray:
        if state is None:
            return np.tile(self.initial_memory(), (n, 1))
        memory = np.array(state, dtype=np.float64).reshape(n, self.memory_size)
        if episode_start is not None:
            memory[np.asarray(episode_start, dtype=bool).reshape(n)] = self.initial_memory()
        return memory

    def normalise(self, torques: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            scaled = np.where(self.torque_limits > 0, torques / self.torque_limits, 0.0)
        return np.clip(scaled, -1.0, 1.0)

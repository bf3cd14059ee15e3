"""The MuJoCo walker env's step path against trajectories recorded from the code before it was made faster: every
observation, reward, episode end and ``info`` value, bit for bit, over falls, truncations, pushes and full stops.

The digests were recorded with main at 41cdafe (``make_digest`` below, unchanged). ``info["cot"]`` is left out: it is
a function of ``positive_work`` and ``distance`` (both digested), computed by a helper with its own tests that may
change on its own."""

import hashlib
import struct
import warnings

import gymnasium as gym
import numpy as np
import pytest

import biped_envs  # noqa: F401  (registers the envs)

# (ID, kwargs, action scale, digest): zero actions down the slope, small and full-range random torques, pushes and
# full stops; every walker, both reward versions.
RECORDED = [
    ("biped_envs/CompassWalkerPassive-v1", {}, 0.0, "29e2d1017826739f"),
    ("biped_envs/CompassWalkerWalk-v1", {}, 0.3, "bef62995f5f12a9a"),
    ("biped_envs/FootedWalkerWalk-v1", {}, 0.3, "90f5b7c16fb66681"),
    ("biped_envs/FootedWalkerStart-v1", {}, 1.0, "058359d48bf86f80"),
    ("biped_envs/FootedWalkerRecover-v1", {"push_interval": 0.3, "stop_probability": 0.3}, 0.2, "f02eae8460d4d0f7"),
    ("biped_envs/KneeWalkerWalk-v1", {}, 0.3, "da9a68f44dc1f65b"),
    ("biped_envs/TorsoWalkerRecover-v0", {"push_interval": 0.3, "stop_probability": 0.3}, 0.2, "f59b473e84cf2077"),
]


def _feed(h, value) -> None:
    if isinstance(value, np.ndarray):
        h.update(str(value.dtype).encode() + value.tobytes())
    elif isinstance(value, float):
        h.update(b"f" + struct.pack("<d", value))
    else:
        h.update(repr((type(value).__name__, value)).encode())


def _feed_step(h, obs, info) -> None:
    for value in (obs, *(info[k] for k in sorted(info) if k != "cot"), *sorted(info)):
        _feed(h, value)


def make_digest(env_id: str, kwargs: dict, scale: float, steps: int = 400, seed: int = 5) -> str:
    """SHA-256 (first 16 hex digits) of a seeded ``gym.make`` rollout under seeded uniform actions times ``scale``,
    200-step episodes, reset on every end: each observation and info (keys, types and values), reward and end."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # the -v0 ID
        env = gym.make(env_id, max_episode_steps=200, **kwargs)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    for _ in range(steps):
        _feed_step(h, obs, info)
        action = (scale * rng.uniform(-1, 1, env.action_space.shape)).astype(np.float32)
        obs, reward, terminated, truncated, info = env.step(action)
        for value in (reward, terminated, truncated):
            _feed(h, value)
        if terminated or truncated:
            _feed_step(h, obs, info)
            obs, info = env.reset()
    env.close()
    return h.hexdigest()[:16]


@pytest.mark.parametrize("env_id, kwargs, scale, digest", RECORDED, ids=[case[0].split("/")[1] for case in RECORDED])
def test_the_step_path_reproduces_the_recorded_trajectories_bit_for_bit(env_id, kwargs, scale, digest):
    assert make_digest(env_id, kwargs, scale) == digest

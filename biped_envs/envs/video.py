"""Writing an episode's frames as an MP4 with imageio (its ffmpeg plugin ships in imageio-ffmpeg).

Gymnasium's ``RecordVideo`` needs moviepy, which is not a dependency of this project; ``record_episode`` is the
same job for one episode of any ``render_mode="rgb_array"`` env.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

import gymnasium as gym
import numpy as np


def write_video(frames: list[np.ndarray], path: str | Path, fps: int) -> Path:
    """Write RGB ``frames`` (each ``(height, width, 3)`` uint8) to the MP4 file ``path``."""
    import imageio.v2 as imageio

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # macro_block_size=1: any frame size, no rescaling to multiples of 16.
    with imageio.get_writer(path, fps=fps, codec="libx264", macro_block_size=1) as writer:
        for frame in frames:
            writer.append_data(frame)
    return path


def record_episode(env: gym.Env, path: str | Path, policy: Callable[[np.ndarray], np.ndarray] | None = None,
                   seed: int | None = None, max_steps: int | None = None) -> Path:
    """Run one episode of ``policy`` (observation → action; zero torque if None) and write its frames to ``path``.

    The env must have ``render_mode="rgb_array"``; the video plays at the env's ``render_fps`` (real time).
    """
    if env.render_mode != "rgb_array":
        raise ValueError(f"record_episode needs render_mode='rgb_array', got {env.render_mode!r}")
    obs, _ = env.reset(seed=seed)
    frames = [env.render()]
    zero = np.zeros(env.action_space.shape, dtype=env.action_space.dtype)
    steps = 0
    while max_steps is None or steps < max_steps:
        obs, _, terminated, truncated, _ = env.step(zero if policy is None else policy(obs))
        frames.append(env.render())
        steps += 1
        if terminated or truncated:
            break
    return write_video(frames, path, env.metadata["render_fps"])

"""Shared test set-up: choose MuJoCo's offscreen backend before any test module imports mujoco."""

import os

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

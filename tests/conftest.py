"""Shared test set-up: choose MuJoCo's offscreen backend before any test module imports mujoco; load scripts."""

import importlib.util
import os
import sys
from pathlib import Path

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")


def load_script(name: str):
    """Import ``scripts/<name>.py`` as a module (the cross-validation scripts are tested through their functions)."""
    path = Path(__file__).resolve().parent.parent / "scripts" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module

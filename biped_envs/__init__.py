"""biped-envs: Gymnasium biped walkers from *A Rule Based Biped Dynamic Walking*, analytic and MuJoCo.

Importing the package registers every environment under the ``biped_envs`` namespace, e.g.
``gymnasium.make("biped_envs/CompassGaitWalk-v0")``.
"""

import os

# MuJoCo picks its OpenGL backend when it is first imported; without a display only EGL renders offscreen.
if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

from biped_envs.registration import register_envs  # noqa: E402  (after the rendering backend is chosen)

__version__ = "0.1.0"

register_envs()

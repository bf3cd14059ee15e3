"""biped-envs: Gymnasium biped walkers from *A Rule Based Biped Dynamic Walking*, analytic and MuJoCo.

Importing the package registers every environment under the ``biped_envs`` namespace, e.g.
``gymnasium.make("biped_envs/CompassGaitWalk-v0")``.
"""

from biped_envs.registration import register_envs

__version__ = "0.1.0"

register_envs()

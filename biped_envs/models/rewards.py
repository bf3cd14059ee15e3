"""The built-in tasks' reward terms and success (``biped_envs.tasks``) for one env, as kernels.

``Task.kernel_coefficients`` packs a task's parameters into the ``K_*`` entries these functions read; the batched
env evaluates them for every env inside its stepping pass (``batch.step_envs``), the single env for its one. They
live here, among the cached kernels, so that the cache check of this package sees a change to them.
"""

from __future__ import annotations

from numba import njit

# Entries of ``Task.kernel_coefficients``.
K_PROGRESS = 0  # PROGRESS_FORWARD (Passive) or PROGRESS_SPEED (level ground)
K_PROGRESS_WEIGHT = 1  # forward_reward_weight or speed_reward_weight
K_TARGET_SPEED = 2
K_HEALTHY = 3
K_ENERGY_WEIGHT = 4
K_CTRL_WEIGHT = 5
K_WEIGHT_LENGTH = 6
K_MIN_STEPS = 7
K_SPEED_SUCCESS = 8  # 1.0 if success also asks for half the target speed on average (Task.asks_mean_speed)
N_KERNEL_COEFFICIENTS = 9
PROGRESS_FORWARD = 0.0
PROGRESS_SPEED = 1.0


@njit(cache=True, nogil=True, _nrt=False)
def kernel_reward_terms(c, dx, dt, positive_work, a0, a1, a2, fallen):
    """The terms of ``reward_terms`` (progress, alive, energy, ctrl) of one env for the coefficients ``c``: the
    same operations in the same order as the methods, so the same bits."""
    if c[K_PROGRESS] == PROGRESS_FORWARD:
        progress = c[K_PROGRESS_WEIGHT] * dx / dt
    else:
        error = abs(dx / dt - c[K_TARGET_SPEED]) / c[K_TARGET_SPEED]
        score = 1.0 - error
        # np.maximum(-1, score): a NaN score stays NaN
        progress = c[K_PROGRESS_WEIGHT] * (-1.0 if score < -1.0 else score)
    alive = c[K_HEALTHY] * (0.0 if fallen else 1.0)
    energy = -c[K_ENERGY_WEIGHT] * positive_work / c[K_WEIGHT_LENGTH]
    ctrl = -c[K_CTRL_WEIGHT] * (a0 * a0 + a1 * a1 + a2 * a2)  # numpy sums the squares in this order
    return progress, alive, energy, ctrl


@njit(cache=True, nogil=True, _nrt=False)
def kernel_is_success(c, fallen, steps_taken, at_rest, distance, duration):
    """``is_success`` of one env for the coefficients ``c``."""
    success = (not fallen) and steps_taken >= c[K_MIN_STEPS] and not at_rest
    if c[K_SPEED_SUCCESS] != 0.0:
        success = success and distance >= 0.5 * c[K_TARGET_SPEED] * duration
    return success

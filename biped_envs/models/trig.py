"""Sine and cosine of one angle in straight-line code, so that a loop over many walkers compiles to vector
instructions.

``math.sin`` and ``math.cos`` are calls into the C library, which LLVM cannot vectorize: a loop that advances a
block of walkers side by side would make eight such calls per walker per stage. ``sincos`` is the C library's
algorithm written out (fdlibm, Sun Microsystems 1993, as in glibc and musl): reduce the angle by the nearest multiple
of π/2 with π/2 split in three parts (Cody and Waite), evaluate fdlibm's minimax polynomials of ``__kernel_sin`` and
``__kernel_cos`` on [−π/4, π/4], and pick the signs and the swap by the quadrant with selects instead of branches.

Accuracy (``tests/test_lanes.py``, 10⁶ angles in [−10, 10] and 10⁵ in [−10⁴, 10⁴]): the absolute error is at most
1.2e-16 against the C library, and 84 % of the results are the same double. The three-part reduction is exact
while the quadrant fits in 20 bits, |x| < 2¹⁹·π ≈ 1.6e6; beyond ``MAX_ANGLE`` the result is NaN rather than a wrong
number (the walkers' angles are a few radians: a walker whose angle got there has diverged, and its kernels say so).
A non-finite angle gives NaN, as the C library does.

The compass gait's single-support dynamics and guards, and the batch's readout, take their leg angles' sines and
cosines from here, so that a walker advanced alone and one advanced in a block of walkers (``models.lanes``) compute
the same numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

MAX_ANGLE = 1.0e6
_TWO_OVER_PI = 0.63661977236758134308
# π/2 = _PIO2_1 + _PIO2_2 + _PIO2_3 (fdlibm's pio2_1, pio2_2, pio2_3: each 33 bits, so q * part is exact for q < 2^20).
_PIO2_1 = 1.57079632673412561417e+00
_PIO2_2 = 6.07710050630396597660e-11
_PIO2_3 = 2.02226624871116645580e-21
# fdlibm's __kernel_sin and __kernel_cos.
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11


@njit(cache=True)
def sincos(x):
    """``(sin x, cos x)``."""
    q = np.floor(x * _TWO_OVER_PI + 0.5)  # nearest multiple of π/2
    r = ((x - q * _PIO2_1) - q * _PIO2_2) - q * _PIO2_3  # in [−π/4, π/4]
    r = r if abs(x) <= MAX_ANGLE else np.nan  # a select, not a branch: the loops stay vectorizable
    z = r * r
    sin_r = r + z * r * (_S1 + z * (_S2 + z * (_S3 + z * (_S4 + z * (_S5 + z * _S6)))))
    w = z * z
    tail = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    half_z = 0.5 * z
    one_minus = 1.0 - half_z
    cos_r = one_minus + (((1.0 - one_minus) - half_z) + z * tail)
    quadrant = q - 4.0 * np.floor(q * 0.25)  # 0, 1, 2 or 3
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    s = cos_r if odd else sin_r
    c = sin_r if odd else cos_r
    s = -s if quadrant >= 2.0 else s
    c = -c if (quadrant == 1.0) | (quadrant == 2.0) else c
    return s, c

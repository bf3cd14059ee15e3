"""Dense solves for the small systems of the kernels (numba's np.linalg would pull in SciPy's LAPACK)."""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def solve_in_place(a, b):
    """Solve ``a x = b`` by Gaussian elimination with partial pivoting; overwrites ``a`` and returns x in ``b``."""
    n = b.shape[0]
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(a[row, col]) > abs(a[pivot, col]):
                pivot = row
        if pivot != col:
            for c in range(n):
                a[col, c], a[pivot, c] = a[pivot, c], a[col, c]
            b[col], b[pivot] = b[pivot], b[col]
        inv = 1.0 / a[col, col]
        for row in range(col + 1, n):
            f = a[row, col] * inv
            if f != 0.0:
                for c in range(col, n):
                    a[row, c] -= f * a[col, c]
                b[row] -= f * b[col]
    for col in range(n - 1, -1, -1):
        acc = b[col]
        for c in range(col + 1, n):
            acc -= a[col, c] * b[c]
        b[col] = acc / a[col, col]
    return b


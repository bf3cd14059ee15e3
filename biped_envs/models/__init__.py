"""Physics of the analytic walkers as numba kernels on float arrays; no Gymnasium here.

Conventions (docs/conventions.md): slope frame with x along the ground in the walking direction and y along its
normal; leg angles from the ground normal to the foot→hip line, positive when the hip is ahead of the foot; the
gait state ``(θ_st, θ_sw, θ̇_st, θ̇_sw)``; torques on legs, positive in the sense in which leg angles grow.

Numba caches each compiled kernel beside its source and checks only that file's time stamp, so a kernel that
inlines or calls one from another module would keep running stale machine code after that module changes. Before
any kernel is imported, this package compares a hash of all its sources with the one the cache was built from and
clears the cache when they differ.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

_HERE = Path(__file__).resolve().parent
_CACHE = _HERE / "__pycache__"
_STAMP = _CACHE / "numba_sources.sha256"


def _invalidate_stale_kernel_cache() -> None:
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sorted(_HERE.glob("*.py")))).hexdigest()
    try:
        if _STAMP.exists() and _STAMP.read_text() == digest:
            return
        for cached in list(_CACHE.glob("*.nbi")) + list(_CACHE.glob("*.nbc")):
            cached.unlink(missing_ok=True)
        _CACHE.mkdir(exist_ok=True)
        _STAMP.write_text(digest)
    except OSError:  # a read-only install: numba then does not cache there either
        pass


_invalidate_stale_kernel_cache()

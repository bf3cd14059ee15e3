"""Physics of the analytic walkers as numba kernels on float arrays; no Gymnasium here.

Conventions (docs/conventions.md): slope frame with x along the ground in the walking direction and y along its
normal; leg angles from the ground normal to the foot→hip line, positive when the hip is ahead of the foot; the
gait state ``(θ_st, θ_sw, θ̇_st, θ̇_sw)``; torques on legs, positive in the sense in which leg angles grow.

Where the compiled kernels live is numba's choice, made once per source directory (``kernel_cache_dir``):
``NUMBA_CACHE_DIR`` if set, else ``__pycache__`` beside the sources if it is writable (a checkout, an editable or a
user install), else the user's cache directory (``~/.cache/numba/…``: a read-only site-packages). Either way a
process from any working directory finds them again.

Numba checks only each kernel's own file's time stamp, so a kernel that inlines or calls one from another module
would keep running stale machine code after that module changes. Before any kernel is imported, this package
compares a hash of all its sources with the one the cache was built from and clears the cache of this directory when
they differ. Nothing outside this package caches code compiled from these kernels: the tests compile their helpers
afresh in each session (``tests/test_lanes.py::test_no_test_helper_is_cached``).

Compiling every kernel from an empty cache takes minutes; ``python -m biped_envs._compile`` (which the README's
set-up runs) does it ahead and marks the cache complete. Until it has, importing the package prints one line
saying that the first use of each analytic env compiles its kernels, and about how long that takes (the MuJoCo
envs call none).
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

from numba.core.caching import CacheImpl

_HERE = Path(__file__).resolve().parent
_STAMP = "numba_sources.sha256"
_COMPILED = "numba_kernels_compiled"


def kernel_cache_dir(source_dir: Path = _HERE) -> Path | None:
    """The directory numba caches the kernels of the sources in ``source_dir`` in (None: numba cannot cache)."""
    sources = sorted(source_dir.glob("*.py"))
    if not sources:
        return None

    def probe():  # numba's locators read only the function's first line number
        pass

    for locator_class in CacheImpl._locator_classes:
        locator = locator_class.from_function(probe, str(sources[0]))
        if locator is not None:
            return Path(locator.get_cache_path())
    return None


def _sources_digest() -> str:
    return hashlib.sha256(b"".join(p.read_bytes() for p in sorted(_HERE.glob("*.py")))).hexdigest()


def _invalidate_stale_kernel_cache() -> bool:
    """Clear the caches built from other sources; True if the cache holds every kernel (``mark_kernels_compiled``)
    of these sources."""
    cache = kernel_cache_dir()
    if cache is None:
        return False
    digest = _sources_digest()
    stamp = cache / _STAMP
    try:
        if stamp.exists() and stamp.read_text() == digest:
            return (cache / _COMPILED).exists()
        for cached in list(cache.glob("*.nbi")) + list(cache.glob("*.nbc")):
            cached.unlink(missing_ok=True)
        (cache / _COMPILED).unlink(missing_ok=True)
        cache.mkdir(parents=True, exist_ok=True)
        stamp.write_text(digest)
    except OSError:  # numba's locator found the directory writable; if that changed, numba cannot cache either
        pass
    return False


def mark_kernels_compiled() -> None:
    """Record that the cache holds every kernel of the current sources (``biped_envs._compile``)."""
    cache = kernel_cache_dir()
    if cache is not None and (cache / _STAMP).exists() and (cache / _STAMP).read_text() == _sources_digest():
        (cache / _COMPILED).write_text("")


#: Whether the cache held every kernel of these sources when the package was imported.
KERNELS_COMPILED = _invalidate_stale_kernel_cache()
if not KERNELS_COMPILED:
    print("biped_envs: the numba kernels are not all compiled yet; the first use of each analytic env compiles its "
          "own (a few minutes in all on 2 cores, cached afterwards). `python -m biped_envs._compile` does it ahead.",
          file=sys.stderr)

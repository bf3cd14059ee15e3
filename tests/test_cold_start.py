"""Where the compiled kernels live, when they count as stale, and what a user with a cold cache is told.

Each check imports ``biped_envs.models`` in a fresh interpreter with ``NUMBA_CACHE_DIR`` pointing at a temporary
directory (numba's first choice of cache location), from another working directory; nothing is compiled.
"""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
COLD_MESSAGE = "the numba kernels are not all compiled yet"


def _python(code: str, cache: Path, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache), "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-c", code], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300, check=True)


def test_the_cache_location_is_numbas_and_found_from_any_directory(tmp_path):
    cache = tmp_path / "cache"
    here = _python("import biped_envs.models as m; print(m.kernel_cache_dir())", cache, tmp_path).stdout.split()
    assert Path(here[0]).parent == cache and Path(here[0]).name.startswith("models_")
    elsewhere = _python("import biped_envs.models as m; print(m.kernel_cache_dir())", cache, ROOT / "docs")
    assert elsewhere.stdout.split()[0] == here[0]


def test_a_cold_cache_says_so_in_one_line_until_every_kernel_is_compiled(tmp_path):
    cache = tmp_path / "cache"
    first = _python("import biped_envs.models", cache, tmp_path)
    assert COLD_MESSAGE in first.stderr and len(first.stderr.strip().splitlines()) == 1
    assert "python -m biped_envs._compile" in first.stderr
    _python("import biped_envs.models as m; m.mark_kernels_compiled()", cache, tmp_path)
    warm = _python("import biped_envs.models as m; print(m.KERNELS_COMPILED)", cache, tmp_path)
    assert COLD_MESSAGE not in warm.stderr and warm.stdout.strip() == "True"


def test_changed_sources_clear_the_kernels(tmp_path):
    """A stamp of other sources: every cached kernel of the package goes, and the mark of a complete cache with
    them."""
    cache = tmp_path / "cache"
    dirs = _python("import biped_envs.models as m; m.mark_kernels_compiled(); print(m.kernel_cache_dir())", cache,
                   tmp_path).stdout.split()
    models_dir = Path(dirs[0])
    stale = [models_dir / "walker.walker_step-247.py311.nbi", models_dir / "walker.walker_step-247.py311.1.nbc"]
    for path in stale:
        path.write_bytes(b"stale")
    kept = models_dir / "unrelated.txt"
    kept.write_text("")
    (models_dir / "numba_sources.sha256").write_text("the hash of other sources")
    result = _python("import biped_envs.models as m; print(m.KERNELS_COMPILED)", cache, tmp_path)
    assert result.stdout.strip() == "False" and COLD_MESSAGE in result.stderr
    assert not any(path.exists() for path in stale) and kept.exists()
    assert not (models_dir / "numba_kernels_compiled").exists()

"""Compile every numba kernel the envs call, ahead of first use, so that no env stalls on it later.

    python -m biped_envs._compile            # scripts/bootstrap.sh runs this; says what it does and how long it took
    python -m biped_envs._compile --report   # and the number of compiled specialisations of each kernel
    python -m biped_envs._compile --if-needed  # only if the cache lacks a kernel of the current sources

The kernels are cached where ``biped_envs.models.kernel_cache_dir`` says (numba's own choice: ``__pycache__``
beside the sources if writable, else ``NUMBA_CACHE_DIR`` or the user's cache directory), so a later process, from
any working directory, loads them in about a second. Compiling runs every path of the single and the batched env
once: each task (a start from a gait state and from rest), both action dtypes of the batch, the kernels' tasks and a
task the kernels do not know, the serial and the threaded batch. When it finishes it writes the mark that
``biped_envs.models`` looks for before it warns that the first use will compile.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np
from numba.core import event

#: Wall time (s) of the compile from an empty cache, measured on this project's 2-core machine under load
#: (docs/benchmarks.md, "Cold start"); the message at import quotes it.
EXPECTED_COLD_SECONDS = 240


def warm_up() -> None:
    """Run each env path once (a few steps each), compiling or loading every kernel it calls."""
    with warnings.catch_warnings():  # Gymnasium's "-v0 is out of date": the kernels are the same in every version
        warnings.simplefilter("ignore", DeprecationWarning)
        _run_every_env_path()


def _run_every_env_path() -> None:
    import gymnasium as gym

    import biped_envs  # noqa: F401  (registers the envs)
    from biped_envs.models import batch
    from biped_envs.tasks import TASKS

    for task in TASKS:
        env = gym.make(f"biped_envs/CompassGait{task}-v0")
        env.reset(seed=0)
        for action in (np.zeros(3), np.ones(3, dtype=np.float32)):
            env.step(action)
        env.unwrapped.reset(options={"init_state": [-0.2, 0.2, 0.0, 0.0]})  # standing at rest from a gait state
        env.step(np.zeros(3))
    generic = type("GenericWalk", (TASKS["Walk"],), {})()  # the batch's path for tasks the kernels do not know
    for num_envs in (2, 2 * batch.PARALLEL_MIN_ROWS):
        for kwargs in ({"task": "Recover", "stop_probability": 0.5}, {"task": generic}):
            envs = gym.make_vec("biped_envs/CompassGaitWalk-v0", num_envs=num_envs, max_episode_steps=3, **kwargs)
            envs.reset(seed=0)
            for dtype in (np.float32, np.float64, np.float32):  # the third step ends every episode: autoresets
                envs.step(np.ones((num_envs, 3), dtype=dtype))


def specialisations() -> dict[str, int]:
    """Compiled specialisations of each kernel of ``biped_envs.models`` in this process."""
    import importlib
    import pkgutil

    from numba.core.registry import CPUDispatcher

    import biped_envs.models as models

    counts = {}
    for info in pkgutil.iter_modules(models.__path__):
        module = importlib.import_module(f"biped_envs.models.{info.name}")
        for name, value in vars(module).items():
            if isinstance(value, CPUDispatcher) and value.__module__ == module.__name__ and value.signatures:
                counts[f"{info.name}.{name}"] = len(value.signatures)
    return counts


def compile_times(events) -> dict[str, float]:
    """Wall seconds each kernel's compiles took, from numba's ``numba:compile`` events (inclusive: a kernel's time
    holds that of the kernels it compiled on the way)."""
    started, times = {}, {}
    for timestamp, compile_event in events:
        dispatcher = compile_event.data["dispatcher"]
        key = (id(dispatcher), str(compile_event.data["args"]))
        if compile_event.is_start:
            started[key] = timestamp
        elif key in started:
            name = f"{dispatcher.py_func.__module__.rsplit('.', 1)[-1]}.{dispatcher.py_func.__name__}"
            times[name] = times.get(name, 0.0) + timestamp - started.pop(key)
    return times


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--report", action="store_true", help="print each kernel's compiled specialisations")
    parser.add_argument("--if-needed", action="store_true",
                        help="do nothing if the cache already holds every kernel of the current sources")
    args = parser.parse_args(argv)
    from biped_envs import models

    if args.if_needed and models.KERNELS_COMPILED:
        return 0

    cache = models.kernel_cache_dir()
    print(f"biped_envs: compiling the numba kernels into {cache} (from an empty cache about "
          f"{EXPECTED_COLD_SECONDS // 60} minutes on 2 cores; seconds when they are cached) ...", flush=True)
    start = time.perf_counter()
    with event.install_recorder("numba:compile") as recorder:
        warm_up()
    models.mark_kernels_compiled()
    print(f"biped_envs: every kernel compiled or loaded in {time.perf_counter() - start:.0f} s", flush=True)
    if args.report:
        times = compile_times(recorder.buffer)
        print("compile wall time per kernel (s, inclusive of the kernels compiled inside it), top 12:")
        for name, seconds in sorted(times.items(), key=lambda item: -item[1])[:12]:
            print(f"  {name}: {seconds:.1f}")
        counts = specialisations()
        for name, count in sorted(counts.items()):
            print(f"  {name}: {count}")
        print(f"  {len(counts)} kernels, {sum(counts.values())} specialisations")
    return 0


if __name__ == "__main__":
    sys.exit(main())

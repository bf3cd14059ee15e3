"""Mutation testing of the physics kernels, the tasks and the batched env (issue 20), with cosmic-ray.

Not part of CI: a run takes tens of minutes (install cosmic-ray with `pip install -e ".[mutation]"`). It
regenerates the numbers of docs/mutation.md:

    nice -n 10 env PYTHONPATH=. python scripts/mutation.py [--sample 70] [--seed 20] [--out runs/mutation.json]
    nice -n 10 env PYTHONPATH=. python scripts/mutation.py --only 'biped_envs/tasks.py:core/NumberReplacer:181' ...

cosmic-ray (``cosmic_ray.commands.init``) enumerates every mutation of the target files; this script keeps those of
the operators in ``OPERATORS`` (a change a plausible bug makes; not the bitwise, shift, modulo and power
replacements, which on floats only raise, nor ``RemoveDecorator``, a no-op on ``@njit`` here), draws a fixed-seed
sample stratified over the files (``sample``), and applies each (``cosmic_ray.mutating.mutate_and_test``) to a
scratch copy of the checkout, never to the checkout itself, then runs that file's tests (``TESTS``) there. A
mutant is killed when its tests fail or time out.

The kernels run as plain Python (``NUMBA_DISABLE_JIT=1``): a mutated kernel would otherwise be recompiled, minutes
per mutant. ``python scripts/mutation.py pytest ARGS`` is the test command: pytest with numba's disabled ``@njit``
leaving ``py_func`` on the function, as a dispatcher has it (the envs call ``n_substeps.py_func``).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import shlex
import shutil
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# The package's cache management (models/__init__.py) is not physics; the kernels run uncompiled here.
TARGETS = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "biped_envs" / "models").glob("*.py")
                 if p.name != "__init__.py") + ["biped_envs/tasks.py", "biped_envs/vector.py"]
_PHYSICS = ["tests/test_compass_gait_physics.py", "tests/test_double_support.py", "tests/test_foot_rotation.py"]
_ENVS = ["tests/test_reward_order.py", "tests/test_analytic_envs.py"]
_VECTOR = ["tests/test_vector.py", "tests/test_vector_autoreset.py"]
# Left out of the selections below: tests of a minute or more without the JIT (long walks, a 1000-env batch,
# PPO, the thread pool, pickling, forks), and the repeats of a test over more walkers.
_SLOW = ("not success_earns_more and not walks_indefinitely and not follows_gym_make and not ppo_learns"
         " and not large_batch and not forked and not pickled and not whichever and not 1000"
         " and not kwargs2")
# The exact tests (issue 20), first: a second or two in all, they kill most mutants before the slower ones run.
_EXACT = ["tests/test_exact_outputs.py", "tests/test_exact_physics.py", "tests/test_exact_guards.py"]
# The tests run on a mutant of each file (pytest arguments): the ones that exercise it, seconds without the JIT.
TESTS = {
    "biped_envs/models/batch.py": [*_EXACT, *_VECTOR, "-k", _SLOW],
    "biped_envs/models/compass_gait.py": [*_EXACT, *_PHYSICS, "tests/test_analytic_envs.py", "-k", _SLOW],
    "biped_envs/models/integrator.py": [*_EXACT, *_PHYSICS],
    # tests/test_lanes.py records a 500-env batch (minutes without the JIT); the batch against SyncVectorEnv steps
    # the lanes
    "biped_envs/models/lanes.py": [*_EXACT, *_VECTOR, "-k", _SLOW],
    "biped_envs/models/linalg.py": [*_EXACT, *_PHYSICS],
    "biped_envs/models/params.py": [*_EXACT, "tests/test_validation.py", *_PHYSICS],
    "biped_envs/models/rewards.py": [*_EXACT, *_ENVS, "-k", _SLOW],
    "biped_envs/models/rimless_wheel.py": [*_EXACT, "tests/test_rimless_and_simplest.py"],
    "biped_envs/models/simplest_walker.py": [*_EXACT, "tests/test_rimless_and_simplest.py"],
    "biped_envs/models/systems.py": [*_EXACT, *_PHYSICS],
    "biped_envs/models/trig.py": [*_EXACT, *_PHYSICS],
    "biped_envs/models/walker.py": [*_EXACT, *_PHYSICS, "tests/test_analytic_envs.py", "-k", _SLOW],
    "biped_envs/tasks.py": [*_EXACT, *_ENVS, "tests/test_validation.py", "-k", _SLOW],
    "biped_envs/vector.py": [*_EXACT, *_VECTOR, "-k", _SLOW],
}
# What the scratch copy holds: the package, the tests and what they import.
COPIED = ["biped_envs", "tests", "rule_baselines", "agents", "scripts", "docs", "pyproject.toml"]
# cosmic-ray's operators kept: arithmetic among + - * /, comparisons among == != < <= > >=, the boolean ones,
# numbers, unary minus, loops, exceptions.
OPERATORS = re.compile(
    r"core/(ReplaceBinaryOperator_(Add|Sub|Mul|Div)_(Add|Sub|Mul|Div)"
    r"|ReplaceComparisonOperator_(Eq|NotEq|Lt|LtE|Gt|GtE)_(Eq|NotEq|Lt|LtE|Gt|GtE)"
    r"|AddNot|ReplaceTrueWithFalse|ReplaceFalseWithTrue|ReplaceAndWithOr|ReplaceOrWithAnd"
    r"|ReplaceUnaryOperator_Delete_(USub|Not)|ReplaceUnaryOperator_USub_UAdd|NumberReplacer"
    r"|ZeroIterationForLoop|ReplaceBreakWithContinue|ReplaceContinueWithBreak|ExceptionReplacer)$")


def mutation_id(mutation) -> str:
    """A mutant's name, stable while its file is unchanged: ``file:operator:occurrence``."""
    return f"{Path(mutation.module_path).as_posix()}:{mutation.operator_name}:{mutation.occurrence}"


def all_mutations(paths: list[str]) -> list:
    """Every cosmic-ray mutation of ``paths`` (relative to the checkout) of the operators in ``OPERATORS``."""
    from cosmic_ray.commands.init import init
    from cosmic_ray.work_db import use_db

    with tempfile.TemporaryDirectory() as scratch:
        cwd = os.getcwd()
        os.chdir(ROOT)
        try:
            with use_db(Path(scratch) / "session.sqlite") as db:
                init([Path(p) for p in paths], db, {})
                mutations = [item.mutations[0] for item in db.work_items]
        finally:
            os.chdir(cwd)
    return [m for m in mutations if OPERATORS.match(m.operator_name)]


def sample(mutations: list, size: int, seed: int, least: int = 4) -> list:
    """``size`` mutations (about) drawn without replacement, stratified over the files: each file gets its share
    of ``size`` in proportion to its mutations, and at least ``least`` (or all it has)."""
    by_file = defaultdict(list)
    for m in mutations:
        by_file[Path(m.module_path).as_posix()].append(m)
    rng = random.Random(seed)
    chosen = []
    for path in sorted(by_file):
        pool = sorted(by_file[path], key=mutation_id)
        share = max(least, round(size * len(pool) / len(mutations)))
        chosen += rng.sample(pool, min(share, len(pool)))
    return chosen


def copy_checkout(scratch: Path) -> None:
    for name in COPIED:
        source = ROOT / name
        if source.is_dir():
            shutil.copytree(source, scratch / name, ignore=shutil.ignore_patterns("__pycache__", "*.nb[ic]"))
        else:
            shutil.copy2(source, scratch / name)


def test_command(path: str) -> str:
    return shlex.join([sys.executable, str(Path(__file__).resolve()), "pytest", "-q", "-x", "-p", "no:cacheprovider",
                       *TESTS[path]])


def run(args: argparse.Namespace) -> None:
    from cosmic_ray.mutating import mutate_and_test
    from cosmic_ray.testing import run_tests
    from cosmic_ray.work_item import MutationSpec, TestOutcome, WorkerOutcome

    mutations = all_mutations(TARGETS)
    if args.only:
        named = {mutation_id(m): m for m in mutations}
        missing = [i for i in args.only if i not in named]
        if missing:
            raise SystemExit(f"no such mutant (the file changed?): {missing}")
        chosen = [named[i] for i in args.only]
    else:
        chosen = sample(mutations, args.sample, args.seed)
    print(f"{len(mutations)} mutants of the kept operators; running {len(chosen)}", flush=True)
    scratch = Path(tempfile.mkdtemp(prefix="mutation-"))
    results = []
    try:
        copy_checkout(scratch)
        os.chdir(scratch)
        os.environ.update(NUMBA_DISABLE_JIT="1", NUMBA_CACHE_DIR=str(scratch / "numba-cache"),
                          PYTHONPATH=str(scratch), MUJOCO_GL="egl")
        timeouts = {}
        for path in sorted({Path(m.module_path).as_posix() for m in chosen}):
            start = time.monotonic()
            outcome, output = run_tests(test_command(path), timeout=600)
            if outcome != TestOutcome.SURVIVED:
                raise SystemExit(f"the tests of {path} fail unmutated:\n{output[-3000:]}")
            timeouts[path] = max(60.0, 5.0 * (time.monotonic() - start))
            print(f"baseline {path}: {time.monotonic() - start:.1f} s", flush=True)
        for k, m in enumerate(chosen):
            path = Path(m.module_path).as_posix()
            spec = MutationSpec(module_path=scratch / path, operator_name=m.operator_name, occurrence=m.occurrence,
                                start_pos=m.start_pos, end_pos=m.end_pos, operator_args=m.operator_args,
                                definition_name=m.definition_name)
            start = time.monotonic()
            result = mutate_and_test([spec], test_command(path), timeouts[path])
            if result.worker_outcome == WorkerOutcome.NO_TEST:
                status = "no-mutation"
            elif result.worker_outcome != WorkerOutcome.NORMAL:
                status = "error"
            else:
                status = "killed" if result.is_killed else "survived"
            record = {"id": mutation_id(m), "line": m.start_pos[0], "function": m.definition_name,
                      "status": status, "seconds": round(time.monotonic() - start, 1),
                      "diff": result.diff or ""}
            results.append(record)
            print(f"[{k + 1}/{len(chosen)}] {status:9s} {record['id']} (line {record['line']}, "
                  f"{record['function']}, {record['seconds']} s)", flush=True)
            if status == "survived":
                print(record["diff"], flush=True)
    finally:
        os.chdir(ROOT)
        shutil.rmtree(scratch, ignore_errors=True)
        if args.out:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(results, indent=1))
    judged = [r for r in results if r["status"] in ("killed", "survived")]
    killed = sum(r["status"] == "killed" for r in judged)
    print(f"score: {killed}/{len(judged)} killed ({100.0 * killed / max(1, len(judged)):.1f} %)")
    for path in sorted({r["id"].split(":")[0] for r in judged}):
        of_file = [r for r in judged if r["id"].startswith(path + ":")]
        print(f"  {path}: {sum(r['status'] == 'killed' for r in of_file)}/{len(of_file)}")
    print("survivors:", *[r["id"] for r in judged if r["status"] == "survived"], sep="\n  ")


def pytest_without_jit(arguments: list[str]) -> int:
    """pytest with numba's disabled ``@njit`` returning the function with ``py_func`` set to itself."""
    from numba.core import decorators

    jit_wrapper = decorators._jit

    def _jit(*args, **kwargs):
        wrap = jit_wrapper(*args, **kwargs)

        def wrapper(func):
            jitted = wrap(func)
            if jitted is func:
                func.py_func = func
            return jitted
        return wrapper

    decorators._jit = _jit
    import pytest

    return pytest.main(arguments)


def main() -> None:
    if sys.argv[1:2] == ["pytest"]:
        raise SystemExit(pytest_without_jit(sys.argv[2:]))
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sample", type=int, default=70, help="mutants to draw, stratified over the files")
    parser.add_argument("--seed", type=int, default=20)
    parser.add_argument("--only", nargs="+", help="run these mutants (ids as printed) instead of a sample")
    parser.add_argument("--out", type=Path, default=ROOT / "runs" / "mutation.json")
    run(parser.parse_args())


if __name__ == "__main__":
    main()

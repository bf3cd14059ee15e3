"""``python -m biped_envs.reproduce [--fast] [--out DIR]``: regenerate the thesis' figures and the claims page."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from biped_envs.reproduce import DEFAULT_OUT, write


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m biped_envs.reproduce", description=__doc__.splitlines()[0])
    parser.add_argument("--fast", action="store_true", help="coarse grids and few steps (the test suite's run)")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder (default docs/thesis/)")
    args = parser.parse_args(argv)
    started = time.time()
    command = "python -m biped_envs.reproduce" + (" --fast" if args.fast else "")
    sections = write(args.out, args.fast, command)
    for s in sections:
        print(f"{s.numbers['seconds']:7.1f} s  {s.title}")
    print(f"wrote {args.out / 'README.md'} in {time.time() - started:.0f} s", file=sys.stderr)


if __name__ == "__main__":
    main()

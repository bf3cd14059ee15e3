#!/usr/bin/env bash
# Create (or refresh) the project's virtual environment in .venv.
# torch goes first, pinned to the CPU wheel this machine keeps (DEVELOPERS.md): letting a dependency pull plain
# "torch" would download a multi-GB CUDA build. The package itself then only asks torch for a range.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
TORCH_SPEC=${TORCH_SPEC:-torch==2.13.0}
stamp=.venv/.bootstrapped
want=$(cat pyproject.toml | sha256sum | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
    # Installed: only the kernels may need compiling again (after the physics sources changed).
    MPLBACKEND=Agg exec .venv/bin/python -m biped_envs._compile --if-needed
fi
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install --quiet --upgrade pip
if ! .venv/bin/python -c "import torch" 2>/dev/null; then
    .venv/bin/python -m pip install --quiet "$TORCH_SPEC"
fi
.venv/bin/python -m pip install --quiet -e ".[dev,distributed,zoo]"
# Compile every numba kernel now (minutes from an empty cache, said as it starts), not at the first env step.
MPLBACKEND=Agg .venv/bin/python -m biped_envs._compile
echo "$want" > "$stamp"

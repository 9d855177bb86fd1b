#!/usr/bin/env bash
# Installs the benchmarks' own Python peers into .venv-bench (from PyPI):
# PyTorch, the training baseline of `oil bench perception`. Not part of the
# test suite or CI: PyPI's Linux wheel of torch brings its CUDA libraries
# (about 3 GB installed), unused on the CPU. Idempotent.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [ ! -x .venv-bench/bin/python ]; then
  python3 -m venv .venv-bench
fi
if ! .venv-bench/bin/python -c "import torch" 2>/dev/null; then
  .venv-bench/bin/pip install --quiet --disable-pip-version-check -r tests/bench/requirements.txt
fi
.venv-bench/bin/python -c "import torch; print('bench peers: torch', torch.__version__)"

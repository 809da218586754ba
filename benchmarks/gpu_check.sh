#!/usr/bin/env bash
# GPU check (never in CI): the `paper` experiment's model through a reduced curriculum on one GPU,
# then its per-tier table; prints samples/s per stage and the peak GPU memory.  Bounded to 8 minutes.
#   benchmarks/gpu_check.sh              on the GPU (trainer=gpu, bf16)
#   benchmarks/gpu_check.sh --compile    with torch.compile
#   benchmarks/gpu_check.sh --cpu        the same path on the CPU with the tiny model (checks the script)
#   benchmarks/gpu_check.sh --dry-run    compose and print the config only
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON="${PYTHON:-.venv/bin/python}"
[ -x "$PYTHON" ] || PYTHON=python3
exec timeout --kill-after=15 "${GPU_CHECK_LIMIT_S:-480}" "$PYTHON" benchmarks/gpu_check.py "$@"
